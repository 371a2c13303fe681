# windworn::contract — the data contract between the stages: model and state bundles (read,
# write, verify), their maps and masks, atomic outputs, checksums, the error vocabulary, the
# rest-surface derivative stencil and the UV triangle rasterizer the stages share. It depends on
# OpenImageIO, nlohmann-json and GLM only, so the simulation and the renderer read
# bundles without linking the mesh pipeline (docs/architecture.md).
add_library(windworn_contract
  src/bundle.cpp
  src/bundle_files.cpp
  src/map_io.cpp
  src/atomic_file.cpp
  src/checksum.cpp
  src/obj_file.cpp
  src/surface_derivatives.cpp
)
add_library(windworn::contract ALIAS windworn_contract)
target_include_directories(windworn_contract PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(windworn_contract
  PUBLIC nlohmann_json::nlohmann_json glm::glm
  PRIVATE OpenImageIO::OpenImageIO fmt::fmt Threads::Threads windworn::warnings)
