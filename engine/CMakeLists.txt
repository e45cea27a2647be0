# The DEM engine. Links Eigen and nlohmann-json only: never SQLite, HTTP or anything of
# orchestrator/ (the engine must stay usable alone).
file(READ ${PROJECT_SOURCE_DIR}/schema/scene.schema.json POREFLOW_SCENE_SCHEMA)
configure_file(SceneSchema.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/SceneSchema.cpp @ONLY)
file(READ ${PROJECT_SOURCE_DIR}/schema/job.schema.json POREFLOW_JOB_SCHEMA)
file(READ ${PROJECT_SOURCE_DIR}/schema/result.schema.json POREFLOW_RESULT_SCHEMA)
configure_file(experiment/Schemas.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/ExperimentSchemas.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/schema/scene.schema.json
             ${PROJECT_SOURCE_DIR}/schema/job.schema.json
             ${PROJECT_SOURCE_DIR}/schema/result.schema.json)

add_library(poreflow_engine STATIC
  BenchCases.cpp
  Checkpoint.cpp
  Domain.cpp
  experiment/ClogStatistics.cpp
  ForceLoop.cpp
  frame/Frame.cpp
  frame/FrameContact.cpp
  frame/FrameGrid.cpp
  Insertion.cpp
  JsonInput.cpp
  Material.cpp
  NeighbourList.cpp
  ParticleStore.cpp
  Scene.cpp
  SceneRunner.cpp
  Simulation.cpp
  ThreadPool.cpp
  TimeStep.cpp
  VtkWriter.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/SceneSchema.cpp
)
target_include_directories(poreflow_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(poreflow_engine PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)
# sqrt never needs to set errno here; without this flag g++ guards every sqrt with a branch to the
# library call. Results are unchanged (IEEE arithmetic is kept; this is not -ffast-math).
target_compile_options(poreflow_engine PRIVATE -fno-math-errno)

# Building the porous frame (engine/frame/VoronoiFrame.cpp) is the only part of the engine that
# needs CGAL: kept in its own library so that the DEM core (which holds the frame's geometry and
# contact, frame/Frame.hpp) builds and links without it.
add_library(poreflow_frame STATIC
  frame/FrameBench.cpp
  frame/FrameMesh.cpp
  frame/FrameVolume.cpp
  frame/VoronoiFrame.cpp
)
target_link_libraries(poreflow_frame PUBLIC poreflow_engine PRIVATE CGAL::CGAL)

# The paper's experiment for one job (engine/experiment/): builds the frame, hence on
# poreflow_frame. (The clog statistics need nothing of it: they are in poreflow_engine.)
add_library(poreflow_experiment STATIC
  experiment/Experiment.cpp
  experiment/JobRunner.cpp
  experiment/JobSetup.cpp
  experiment/JobSpec.cpp
  experiment/JobState.cpp
  experiment/JsonSchema.cpp
  experiment/Measurements.cpp
  experiment/ResultDocument.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/ExperimentSchemas.cpp
)
target_link_libraries(poreflow_experiment PUBLIC poreflow_frame)
# The version lives in one place, the top CMakeLists' project(VERSION).
target_compile_definitions(poreflow_experiment PRIVATE POREFLOW_VERSION="${PROJECT_VERSION}")
target_compile_options(poreflow_experiment PRIVATE -fno-math-errno)
target_compile_options(poreflow_frame PRIVATE -fno-math-errno)
