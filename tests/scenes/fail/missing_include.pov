#version 3.7;
#include "no_such_file.inc"
camera { location -4 look_at 0 }
