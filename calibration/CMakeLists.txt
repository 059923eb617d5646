# pednav_calibration: pure C++17 + Eigen, on top of pednav_core. No Qt.
file(GLOB_RECURSE PEDNAV_CAL_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(pednav_calibration STATIC ${PEDNAV_CAL_SOURCES})
target_include_directories(pednav_calibration PUBLIC include PRIVATE src)
target_link_libraries(pednav_calibration PUBLIC pednav_core PRIVATE nlohmann_json::nlohmann_json)
pednav_warnings(pednav_calibration)
