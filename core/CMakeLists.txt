# pednav_core: pure C++17 + Eigen. Must never link or include Qt.
file(GLOB_RECURSE PEDNAV_CORE_SOURCES CONFIGURE_DEPENDS src/*.cpp src/*.hpp)
add_library(pednav_core STATIC ${PEDNAV_CORE_SOURCES})
target_include_directories(pednav_core PUBLIC include PRIVATE src)
find_package(Threads REQUIRED)
target_link_libraries(pednav_core PUBLIC Eigen3::Eigen Threads::Threads PRIVATE nlohmann_json::nlohmann_json)
pednav_warnings(pednav_core)
set_target_properties(pednav_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The built-in mapping of the sunsided/sensor-fusion folders is the bundled sample mapping,
# compiled in (one copy: edit samples/mappings/sunsided-set2.json).
set(PEDNAV_SUNSIDED_MAPPING_FILE ${PROJECT_SOURCE_DIR}/samples/mappings/sunsided-set2.json)
file(READ ${PEDNAV_SUNSIDED_MAPPING_FILE} PEDNAV_SUNSIDED_MAPPING_JSON)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PEDNAV_SUNSIDED_MAPPING_FILE})
configure_file(src/builtin_mappings.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/builtin_mappings.cpp @ONLY)
target_sources(pednav_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/builtin_mappings.cpp)
