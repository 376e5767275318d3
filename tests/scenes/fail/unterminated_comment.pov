#version 3.7;
camera { location -4 look_at 0 }
/* this comment /* nests */ but is never closed
sphere { 0, 1 }
