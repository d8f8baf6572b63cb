cmake_minimum_required(VERSION 3.16)
project(prr_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

# The PyPI wheels' CMake exports name the include directory of the Python they were built
# with; point their Python targets at this build's Python instead.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
foreach(dep std_msgs geometry_msgs builtin_interfaces)
  if(TARGET ${dep}::${dep}__rosidl_generator_py)
    set_target_properties(${dep}::${dep}__rosidl_generator_py PROPERTIES
      INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS}")
  endif()
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Classification.msg"
  "msg/ContactMetrics.msg"
  "msg/Estimate.msg"
  "msg/ImpedanceSetpoint.msg"
  "msg/PlannerEvent.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

# The wheels keep their ament index and CMake configs in the Python environment's prefix
# (a venv's share/); sourcing the install puts that prefix on the paths, so that the ROS
# tools and ament_index find sensor_msgs and the other wheel packages.
execute_process(
  COMMAND "${Python3_EXECUTABLE}" -c "import sys; print(sys.prefix, end='')"
  OUTPUT_VARIABLE PRR_PYTHON_PREFIX
  COMMAND_ERROR_IS_FATAL ANY)
configure_file(env-hooks/0_python_prefix.dsv.in
  "${CMAKE_CURRENT_BINARY_DIR}/env-hooks/0_python_prefix.dsv" @ONLY)
configure_file(env-hooks/0_python_prefix.sh.in
  "${CMAKE_CURRENT_BINARY_DIR}/env-hooks/0_python_prefix.sh" @ONLY)
ament_environment_hooks(
  "${CMAKE_CURRENT_BINARY_DIR}/env-hooks/0_python_prefix.dsv"
  "${CMAKE_CURRENT_BINARY_DIR}/env-hooks/0_python_prefix.sh")

ament_export_dependencies(rosidl_default_runtime)
ament_package()
