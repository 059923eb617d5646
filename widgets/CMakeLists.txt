# pednav_widgets: Qt Widgets + Qwt views on top of the pure libraries.
file(GLOB_RECURSE PEDNAV_WIDGETS_SOURCES CONFIGURE_DEPENDS src/*.cpp src/*.hpp include/*.hpp)
add_library(pednav_widgets STATIC ${PEDNAV_WIDGETS_SOURCES} ${CMAKE_SOURCE_DIR}/resources/pednav.qrc)
set_target_properties(pednav_widgets PROPERTIES AUTOMOC ON AUTORCC ON)
target_include_directories(pednav_widgets PUBLIC include PRIVATE src)
target_link_libraries(pednav_widgets PUBLIC pednav_calibration pednav_core Qt5::Widgets Qt5::Concurrent Qwt::Qwt)
pednav_warnings(pednav_widgets)
