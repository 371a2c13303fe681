windworn_add_test(test_kernels LABEL opencl
  SOURCES test_kernels.cpp
  LIBS windworn::sim windworn::kernels)
