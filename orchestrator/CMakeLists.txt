# The job directory: one definition shared by the CLI, the daemon and a batch executor.
add_library(poreflow_jobdir STATIC jobdir/JobDirectory.cpp)
target_include_directories(poreflow_jobdir PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(poreflow_jobdir PUBLIC poreflow_experiment)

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
target_link_libraries(poreflow PRIVATE poreflow_core poreflow_io poreflow_stats poreflow_frame poreflow_bench
                      poreflow_experiment poreflow_jobdir)
