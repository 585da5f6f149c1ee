# One GoogleTest executable per folder under test.
foreach(dir core device ui app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
if(ICOCAL_FUZZ)
  add_subdirectory(fuzz)
endif()
