# base/: where the programs find their resources, and the axes' round ticks.
cotilt_add_test(NAME test_base_resources SOURCES test_resources.cpp LIBS cotilt_base TIMEOUT 30)
cotilt_add_test(NAME test_base_nice_ticks SOURCES test_nice_ticks.cpp LIBS cotilt_base TIMEOUT 30)
