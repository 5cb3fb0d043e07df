slvnav_add_test(test_cross_light
  SOURCES test_test_vectors.cpp
  LIBRARIES slvnav_cross_light_core)
