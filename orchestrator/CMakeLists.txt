# The orchestrator, one library per folder; only store/ links SQLite and only api/ and client/
# link cpp-httplib (the engine's libraries link neither):
#   jobdir    the job directory, shared by the CLI, the daemon and a batch executor
#   store     the SQLite connection and the migrations of schema/migrations/
#   queue     the job queue, a state machine in SQL        -> store
#   workers   the in-process executor (worker threads)     -> queue, jobdir, the engine's experiment
#   diagram   the phase diagram and the Froude fit          -> store, the engine's stats and experiment
#   api       the HTTP/JSON routes of /api/v1               -> workers, queue, diagram
#   client    the CLI's HTTP client of /api/v1
#   cli       the `poreflow` executable;  daemon  the `poreflowd` executable
find_package(SQLite3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

add_library(poreflow_jobdir STATIC jobdir/JobDirectory.cpp jobdir/FillCache.cpp)
target_include_directories(poreflow_jobdir PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(poreflow_jobdir PUBLIC poreflow_experiment)

add_subdirectory(store)
add_library(poreflow_store STATIC store/Database.cpp store/Migrations.cpp ${CMAKE_CURRENT_BINARY_DIR}/store/MigrationList.cpp)
target_include_directories(poreflow_store PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(poreflow_store PUBLIC SQLite::SQLite3)

add_library(poreflow_queue STATIC queue/JobQueue.cpp queue/EventHub.cpp)
target_link_libraries(poreflow_queue PUBLIC poreflow_store nlohmann_json::nlohmann_json)

add_library(poreflow_workers STATIC workers/WorkerPool.cpp)
target_link_libraries(poreflow_workers PUBLIC poreflow_queue poreflow_jobdir poreflow_experiment)

add_library(poreflow_diagram STATIC diagram/PhaseDiagram.cpp)
target_link_libraries(poreflow_diagram PUBLIC poreflow_store poreflow_stats poreflow_experiment)

file(READ ${PROJECT_SOURCE_DIR}/schema/sweep.schema.json POREFLOW_SWEEP_SCHEMA)
configure_file(api/SweepSchema.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/api/SweepSchema.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/schema/sweep.schema.json)
# The page (web/) as bytes in the daemon; regenerated when a file of it changes.
file(GLOB_RECURSE POREFLOW_WEB_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/web/*)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/api/WebAssets.cpp
  COMMAND ${CMAKE_COMMAND} -DWEB_DIR=${PROJECT_SOURCE_DIR}/web -DOUT=${CMAKE_CURRENT_BINARY_DIR}/api/WebAssets.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/api/EmbedWeb.cmake
  DEPENDS ${POREFLOW_WEB_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/api/EmbedWeb.cmake
  COMMENT "Embedding the page of web/ into poreflowd")
add_library(poreflow_api STATIC api/EngineSpeed.cpp api/HttpServer.cpp api/RequestHead.cpp api/Metrics.cpp api/Routes.cpp api/StudyReader.cpp api/SweepRequest.cpp
            api/WebRoutes.cpp ${CMAKE_CURRENT_BINARY_DIR}/api/SweepSchema.cpp ${CMAKE_CURRENT_BINARY_DIR}/api/WebAssets.cpp)
target_link_libraries(poreflow_api PUBLIC poreflow_workers poreflow_queue poreflow_diagram poreflow_io poreflow_bench PkgConfig::HTTPLIB)

add_library(poreflow_client STATIC client/DaemonClient.cpp)
target_include_directories(poreflow_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(poreflow_client PUBLIC nlohmann_json::nlohmann_json PRIVATE PkgConfig::HTTPLIB)

add_library(poreflow_options STATIC cli/Options.cpp)
target_link_libraries(poreflow_options PUBLIC poreflow_core)

# The CLI `poreflow`.
add_executable(poreflow
  cli/main.cpp
  cli/SimCommand.cpp
  cli/BenchCommand.cpp
  cli/PointBench.cpp
  cli/ProgressLine.cpp
  cli/FrameCommand.cpp
  cli/RunCommand.cpp
  cli/ClogstatsCommand.cpp
  cli/DaemonCommands.cpp
)
target_link_libraries(poreflow PRIVATE poreflow_core poreflow_io poreflow_stats poreflow_frame poreflow_bench
                      poreflow_experiment poreflow_jobdir poreflow_options poreflow_client)

# The daemon `poreflowd`.
add_executable(poreflowd daemon/main.cpp)
target_link_libraries(poreflowd PRIVATE poreflow_api poreflow_options)
