# windworn::contract — the data contract between the stages: model and state bundles (read,
# write, verify), their maps and masks, atomic outputs, checksums, the error vocabulary. It
# depends on OpenImageIO and nlohmann-json only, so the simulation and the renderer read
# bundles without linking the mesh pipeline (docs/architecture.md).
add_library(windworn_contract
  src/bundle.cpp
  src/bundle_files.cpp
  src/map_io.cpp
  src/atomic_file.cpp
  src/checksum.cpp
)
add_library(windworn::contract ALIAS windworn_contract)
target_include_directories(windworn_contract PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(windworn_contract
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE OpenImageIO::OpenImageIO fmt::fmt windworn::warnings)
