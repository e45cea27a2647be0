# The benchmark fixtures (poreflow bench, tests/bench/compare_liggghts.sh).
add_library(poreflow_bench STATIC
  BenchCases.cpp
  FrameBench.cpp
  LiggghtsExport.cpp
  SpeedCalibration.cpp
)
target_link_libraries(poreflow_bench PUBLIC poreflow_core poreflow_frame)
