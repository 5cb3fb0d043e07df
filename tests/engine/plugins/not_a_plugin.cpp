// An ordinary shared library without the slvnav manifest.
extern "C" __attribute__((visibility("default"))) int some_function() { return 42; }
