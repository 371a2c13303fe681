# windworn::preprocess — model bundles: their format (bundle.cpp), the parametric producer for
# the built-in shapes, and (later) the general mesh pipeline. CGAL stays in few TUs in here.
add_library(windworn_preprocess
  src/bundle.cpp
  src/parametric.cpp
)
add_library(windworn::preprocess ALIAS windworn_preprocess)
target_include_directories(windworn_preprocess PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(windworn_preprocess
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE OpenImageIO::OpenImageIO fmt::fmt windworn::warnings)
