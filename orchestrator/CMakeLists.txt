# The CLI `poreflow` (later also the daemon poreflowd: SQLite store, queue, HTTP API).
add_executable(poreflow
  cli/main.cpp
  cli/SimCommand.cpp
  cli/BenchCommand.cpp
  cli/FrameCommand.cpp
  cli/RunCommand.cpp
  cli/ClogstatsCommand.cpp
  cli/Options.cpp
)
target_link_libraries(poreflow PRIVATE poreflow_engine poreflow_frame poreflow_experiment)
