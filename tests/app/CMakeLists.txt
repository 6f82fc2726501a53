# Tests of app/ (QtTest, offscreen). One cotilt_add_test per suite; append yours.
