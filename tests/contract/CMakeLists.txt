# The data contract: bundle round trips, checksums, atomic commits, format versions, errors, and
# the one OBJ parser.
windworn_add_test(test_contract LABEL unit
  SOURCES test_bundle.cpp test_bundle_integrity.cpp test_obj_file.cpp
  LIBS windworn::contract OpenImageIO::OpenImageIO)
