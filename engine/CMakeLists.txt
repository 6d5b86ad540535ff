# engine/: one run (scene, geometry, contacts, integrator, recorder, output).
add_library(gdsweep_engine STATIC
  atomic_file.cpp
  checkpoint.cpp
  contact_law.cpp
  geometry.cpp
  h5.cpp
  neighbor_list.cpp
  pair_filter.cpp
  placement.cpp
  progress.cpp
  recorder.cpp
  run.cpp
  run_output.cpp
  scene_accuracy.cpp
  scene_presets.cpp
  scene_toml.cpp
  scene_validate.cpp
  surfaces.cpp
  system.cpp
  system_state.cpp
  twins.cpp
  particle_frames.cpp
)
target_include_directories(gdsweep_engine PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
add_dependencies(gdsweep_engine gdsweep_version)  # the provenance header, current before any compile
target_link_libraries(gdsweep_engine
  PUBLIC Eigen3::Eigen gdsweep_hdf5 tomlplusplus::tomlplusplus
  PRIVATE gdsweep_warnings)
