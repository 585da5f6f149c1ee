# icocal_ui: the desktop app's renderer (OpenGL 3.3 core), views and panels (Dear ImGui 1.86), in
# rooms that depend one way (docs/architecture.md; tests/core/test_rooms.cpp keeps it so):
# scene/ uses none of the others; desktop/ and render/ use scene/; control/ uses desktop/ and
# scene/; panels/ uses all four; app.cpp, the window, uses them all.
# Shaders are GLSL files in shaders/, embedded at build time with the body mesh from assets/.
find_package(OpenGL REQUIRED)
pkg_check_modules(GLFW3 REQUIRED IMPORTED_TARGET glfw3)
# GIO's D-Bus client: the desktop portal's file chooser (desktop/portal_dialog.cpp).
pkg_check_modules(GIO REQUIRED IMPORTED_TARGET GLOBAL gio-2.0)
find_package(glm REQUIRED)

# Debian's libimgui-dev: the library with its GLFW and OpenGL3 backends, and stb.
find_path(IMGUI_INCLUDE_DIR imgui.h PATH_SUFFIXES imgui REQUIRED)
find_library(IMGUI_LIBRARY imgui REQUIRED)
find_library(STB_LIBRARY stb REQUIRED)
find_path(STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb REQUIRED)
add_library(icocal_imgui INTERFACE)
target_include_directories(icocal_imgui SYSTEM INTERFACE ${IMGUI_INCLUDE_DIR} ${STB_INCLUDE_DIR}
                                                         ${IMGUI_INCLUDE_DIR}/backends)
target_link_libraries(icocal_imgui INTERFACE ${IMGUI_LIBRARY} ${STB_LIBRARY} ${CMAKE_DL_LIBS})

set(ICOCAL_EMBEDDED_FILES
  shaders/sphere.vert
  shaders/sphere.frag
  shaders/line.vert
  shaders/line.frag
  shaders/body.vert
  shaders/body.frag
  assets/meshes/wearable.obj
)
set(embedded_sources "")
foreach(f IN LISTS ICOCAL_EMBEDDED_FILES)
  list(APPEND embedded_sources ${PROJECT_SOURCE_DIR}/${f})
endforeach()
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/embedded_files.cpp
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/embedded_files.cpp
          -DROOT=${PROJECT_SOURCE_DIR} "-DFILES=${ICOCAL_EMBEDDED_FILES}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/render/embed_files.cmake
  DEPENDS ${embedded_sources} ${CMAKE_CURRENT_SOURCE_DIR}/render/embed_files.cmake
  COMMENT "Embedding shaders and meshes"
  VERBATIM)

add_library(icocal_ui STATIC
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_files.cpp
  # scene/: what the 3-D views show: plain data and geometry, no GL, no ImGui
  scene/camera.cpp
  scene/colour_scale.cpp
  scene/geometry.cpp
  scene/heat_map.cpp
  scene/held_sensor.cpp
  scene/sphere_model.cpp
  scene/turn_guide.cpp
  # desktop/: the window layout, settings, file dialogs and the portal
  desktop/file_dialog.cpp
  desktop/layout.cpp
  desktop/layout_check.cpp
  desktop/portal_dialog.cpp
  desktop/settings.cpp
  # render/: the OpenGL layer, the theme and fonts
  render/frame_stats.cpp
  render/gl_renderer.cpp
  render/overlay.cpp
  render/shader.cpp
  render/theme.cpp
  # control/: the app's state and control: the capture controller and its parts
  control/capture_controller.cpp
  control/capture_requests.cpp
  control/demo_mode.cpp
  control/device_write.cpp
  control/export_actions.cpp
  control/file_requests.cpp
  control/live_view.cpp
  control/plain_errors.cpp
  control/recording_start.cpp
  control/session_keeper.cpp
  control/shortcuts.cpp
  control/simulator_hand.cpp
  control/source_link.cpp
  # panels/: the panels, dialogs and views, drawn with ImGui
  panels/capture_panel.cpp
  panels/device_panel.cpp
  panels/device_view.cpp
  panels/export_panel.cpp
  panels/gravity_dialog.cpp
  panels/guide_overlay.cpp
  panels/input.cpp
  panels/menu_bar.cpp
  panels/panels.cpp
  panels/results_panel.cpp
  panels/sphere_view.cpp
  panels/widgets.cpp
  app.cpp
)
target_include_directories(icocal_ui PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(icocal_ui
  PUBLIC icocal_core glm::glm icocal_imgui
  PRIVATE icocal_warnings PkgConfig::GLFW3 PkgConfig::GIO OpenGL::GL Threads::Threads)
if(TARGET icocal_device)
  target_link_libraries(icocal_ui PUBLIC icocal_device)
  target_compile_definitions(icocal_ui PUBLIC ICOCAL_UI_WITH_DEVICES=1)
endif()
