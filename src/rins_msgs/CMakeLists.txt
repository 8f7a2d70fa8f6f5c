cmake_minimum_required(VERSION 3.8)
project(rins_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

# ROS 2 from Python wheels: the wheels' exported `*__rosidl_generator_py` targets carry the
# include directories of the interpreter they were built with (Python.h and NumPy headers
# under a path that does not exist here), and CMake refuses imported targets that name
# non-existent paths. Re-point only the missing directories to the local interpreter's.
# On a native ROS 2 install every path exists, nothing is missing, and this block is a no-op.
get_directory_property(_rins_imported_targets IMPORTED_TARGETS)
set(_rins_python_found FALSE)
foreach(_target IN LISTS _rins_imported_targets)
  get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _dirs)
    continue()
  endif()
  set(_kept "")
  set(_missing FALSE)
  foreach(_dir IN LISTS _dirs)
    if(_dir MATCHES "^\\$<" OR EXISTS "${_dir}")
      list(APPEND _kept "${_dir}")
    else()
      set(_missing TRUE)
    endif()
  endforeach()
  if(_missing)
    if(NOT _rins_python_found)
      find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
      set(_rins_python_found TRUE)
    endif()
    list(APPEND _kept ${Python3_INCLUDE_DIRS} ${Python3_NumPy_INCLUDE_DIRS})
    list(REMOVE_DUPLICATES _kept)
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
    message(STATUS "rins_msgs: re-pointed missing include directories of ${_target}")
  endif()
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/EncoderAxis.msg"
  "msg/EncoderReading.msg"
  "msg/NavState.msg"
  "msg/NavError.msg"
  "msg/FilterState.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
