# OpenCV core / imgproc / imgcodecs as the imported targets slvnav_opencv::<module>.
# Debian 12's libopencv-{core,imgproc,imgcodecs}-dev ship headers and libraries but no OpenCVConfig.cmake (that is
# in the libopencv-dev meta package), so find_package(OpenCV) is tried first and the plain files are the fallback.
# Included by this plugin and by tests/cross_light_image only (nothing else in slvnav links OpenCV).
include_guard(GLOBAL)

find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs)
foreach(module core imgproc imgcodecs)
  if(TARGET slvnav_opencv::${module})
    continue()
  endif()
  add_library(slvnav_opencv::${module} INTERFACE IMPORTED GLOBAL)
  if(OpenCV_FOUND)
    target_link_libraries(slvnav_opencv::${module} INTERFACE opencv_${module})
    target_include_directories(slvnav_opencv::${module} SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
  else()
    find_path(SLVNAV_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
    find_library(SLVNAV_OPENCV_${module}_LIBRARY NAMES opencv_${module} REQUIRED)
    target_link_libraries(slvnav_opencv::${module} INTERFACE ${SLVNAV_OPENCV_${module}_LIBRARY})
    target_include_directories(slvnav_opencv::${module} SYSTEM INTERFACE ${SLVNAV_OPENCV_INCLUDE_DIR})
  endif()
endforeach()
target_link_libraries(slvnav_opencv::imgproc INTERFACE slvnav_opencv::core)
target_link_libraries(slvnav_opencv::imgcodecs INTERFACE slvnav_opencv::imgproc)
