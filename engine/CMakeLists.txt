# engine/: one run, a folder per part (engine/README.md "Layout"): scene, surfaces, contact (the law),
# lists (neighbour lists), system (grains + primary mass, the integrator), run (the drive loop, recorder,
# checkpoints), twins, output (run file, HDF5, grain frames), common (small shared pieces).
add_library(gdsweep_engine STATIC
  contact/contact_law.cpp
  lists/neighbor_list.cpp
  lists/pair_filter.cpp
  output/atomic_file.cpp
  output/h5.cpp
  output/particle_frames.cpp
  output/run_output.cpp
  run/checkpoint.cpp
  run/progress.cpp
  run/recorder.cpp
  run/run.cpp
  scene/scene_accuracy.cpp
  scene/scene_presets.cpp
  scene/scene_toml.cpp
  scene/scene_validate.cpp
  surfaces/geometry.cpp
  surfaces/surfaces.cpp
  system/placement.cpp
  system/system.cpp
  system/system_state.cpp
  twins/twins.cpp
)
target_include_directories(gdsweep_engine PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
add_dependencies(gdsweep_engine gdsweep_version)  # the provenance header, current before any compile
target_link_libraries(gdsweep_engine
  PUBLIC Eigen3::Eigen gdsweep_hdf5 tomlplusplus::tomlplusplus
  PRIVATE gdsweep_warnings)
