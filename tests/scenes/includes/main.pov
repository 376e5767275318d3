// Local includes: a subdirectory, nested includes (POV-Ray resolves every #include name
// relative to the current directory, so nested ones name "inc/..." too), a standard include.
#version 3.7;
#include "colors.inc"
#include "inc/lamps.inc"
global_settings { assumed_gamma 1 }
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
plane { y, 0 pigment { rgb 0.8 } finish { Shade_Finish } }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb <0.2, 0.6, 0.3> } }
