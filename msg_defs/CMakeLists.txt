cmake_minimum_required(VERSION 3.16)
project(suspension_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

# The PyPI ROS wheels export their *__rosidl_generator_py targets with the include
# paths of the machine that built the wheels. The bootstrap passes this machine's
# Python and numpy include dirs; a normal ROS 2 workspace leaves the option unset.
if(SUSPENSION_MSGS_PYTHON_INCLUDE_DIRS)
  get_property(_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
  foreach(_target IN LISTS _imported)
    if(_target MATCHES "__rosidl_generator_py$")
      set_target_properties(${_target} PROPERTIES
        INTERFACE_INCLUDE_DIRECTORIES "${SUSPENSION_MSGS_PYTHON_INCLUDE_DIRS}")
    endif()
  endforeach()
endif()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/SuspensionState.msg"
  "msg/DamperCommand.msg"
  "msg/SimStatus.msg"
  "msg/ComponentStress.msg"
  "msg/VehicleState.msg"
  "msg/VehicleCommand.msg"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
