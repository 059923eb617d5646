# pednav-cli: headless batch tool (no GUI dependency).
file(GLOB PEDNAV_CLI_SOURCES CONFIGURE_DEPENDS cli/*.cpp)
add_executable(pednav-cli ${PEDNAV_CLI_SOURCES})
target_include_directories(pednav-cli PRIVATE cli)
target_link_libraries(pednav-cli PRIVATE pednav_calibration pednav_core nlohmann_json::nlohmann_json)
pednav_warnings(pednav-cli)

if(PEDNAV_BUILD_GUI)
  # The GUI's windows live in a library so that the gui tests can drive them.
  file(GLOB PEDNAV_GUI_SOURCES CONFIGURE_DEPENDS gui/*.cpp gui/*.hpp)
  list(REMOVE_ITEM PEDNAV_GUI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/gui/main.cpp)
  add_library(pednav_app_gui STATIC ${PEDNAV_GUI_SOURCES})
  set_target_properties(pednav_app_gui PROPERTIES AUTOMOC ON)
  target_include_directories(pednav_app_gui PUBLIC gui)
  target_link_libraries(pednav_app_gui PUBLIC pednav_widgets Qt5::SerialPort Qt5::Svg)
  pednav_warnings(pednav_app_gui)

  add_executable(pednav gui/main.cpp)
  target_link_libraries(pednav PRIVATE pednav_app_gui)
  pednav_warnings(pednav)
endif()
