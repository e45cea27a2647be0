# Building the porous frame of Appendix A is the only part of the engine that needs CGAL; the
# frame's geometry and contact, which the DEM core needs, live in core/frame/.
add_library(poreflow_frame STATIC
  FrameMesh.cpp
  FrameVolume.cpp
  VoronoiFrame.cpp
)
target_link_libraries(poreflow_frame PUBLIC poreflow_core PRIVATE CGAL::CGAL)
target_compile_options(poreflow_frame PRIVATE -fno-math-errno)
