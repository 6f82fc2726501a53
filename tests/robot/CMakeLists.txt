# robot/: protocol parsers, clients over loopback, tele-operation, safety.
cotilt_add_test(NAME test_robot_ur_state SOURCES test_ur_state.cpp LIBS cotilt_robot TIMEOUT 60)
cotilt_add_test(NAME test_robot_natnet SOURCES test_natnet.cpp LIBS cotilt_robot TIMEOUT 60)
cotilt_add_test(NAME test_robot_safety_supervisor SOURCES test_safety_supervisor.cpp LIBS cotilt_robot TIMEOUT 60)
