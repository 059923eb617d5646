# pednav_core: pure C++17 + Eigen. Must never link or include Qt.
file(GLOB_RECURSE PEDNAV_CORE_SOURCES CONFIGURE_DEPENDS src/*.cpp src/*.hpp)
add_library(pednav_core STATIC ${PEDNAV_CORE_SOURCES})
target_include_directories(pednav_core PUBLIC include PRIVATE src)
find_package(Threads REQUIRED)
target_link_libraries(pednav_core PUBLIC Eigen3::Eigen Threads::Threads PRIVATE nlohmann_json::nlohmann_json)
pednav_warnings(pednav_core)
set_target_properties(pednav_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
