add_library(poreflow_core STATIC
  Archive.cpp
  CellGrid.cpp
  Checkpoint.cpp
  ContactState.cpp
  Domain.cpp
  ForceLoop.cpp
  Insertion.cpp
  Material.cpp
  NeighbourList.cpp
  ParticleStore.cpp
  Simulation.cpp
  ThreadPool.cpp
  TimeStep.cpp
  frame/Frame.cpp
  frame/FrameContact.cpp
  frame/FrameGrid.cpp
)
target_include_directories(poreflow_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(poreflow_core PUBLIC Eigen3::Eigen Threads::Threads)
# sqrt never needs to set errno here; without this flag g++ guards every sqrt with a branch to the
# library call. Results are unchanged (IEEE arithmetic is kept; this is not -ffast-math).
target_compile_options(poreflow_core PRIVATE -fno-math-errno)
