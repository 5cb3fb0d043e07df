slvnav_add_test(test_nav_math SOURCES test_nav_math.cpp LIBRARIES slvnav::sdk)
