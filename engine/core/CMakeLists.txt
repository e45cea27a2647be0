add_library(poreflow_core STATIC
  Archive.cpp
  CellGrid.cpp
  Checkpoint.cpp
  ContactState.cpp
  Domain.cpp
  ForceLoop.cpp
  Insertion.cpp
  Integrator.cpp
  Material.cpp
  NeighbourList.cpp
  ParticleStore.cpp
  SimdPath.cpp
  Simulation.cpp
  ThreadPool.cpp
  TimeStep.cpp
  contact/PairBatch.cpp
  frame/Frame.cpp
  frame/FrameContact.cpp
  frame/FrameGrid.cpp
)
target_include_directories(poreflow_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(poreflow_core PUBLIC Eigen3::Eigen Threads::Threads)
# sqrt never needs to set errno here; without this flag g++ guards every sqrt with a branch to the
# library call. Results are unchanged (IEEE arithmetic is kept; this is not -ffast-math).
target_compile_options(poreflow_core PRIVATE -fno-math-errno)
# No product and sum fused into one rounding, even where -march=native brings FMA: the pair
# kernel's paths and the scalar law then give the same bits in every build (docs/engine.md).
target_compile_options(poreflow_core PRIVATE -ffp-contract=off)
# The pair kernel's caps are selects (PairBatch.cpp), and so is the integrator's non-finite test
# (Integrator.cpp): g++ vectorises such loops only when it may assume that no floating-point trap
# is enabled (none is, anywhere in poreflow). Values are unchanged: this is not -ffast-math.
set_source_files_properties(contact/PairBatch.cpp Integrator.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
