#version 3.7;
camera { location -4 look_at 0 }
#declare S = "never closed;
sphere { 0, 1 }
