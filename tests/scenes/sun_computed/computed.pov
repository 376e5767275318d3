// A far sun whose position is computed: sunpos.inc's SunPos macro (1e9 units away), a
// #declare'd colour from colors.inc, and a transform after the location; the camera's
// location is computed too.
#version 3.7;
#include "colors.inc"
#include "sunpos.inc"
global_settings { assumed_gamma 1 }
#declare Cam = <0, 3, -3> * 2;
camera { location Cam look_at <0, 0, 0> angle 60 }
#declare Sun_Colour = White * <1, 0.9, 0.7>;
#declare Sun_Turn = 10;
light_source { SunPos(2026, 6, 21, 15, 0, -75, 39.95, -75.17) Sun_Colour
  rotate Sun_Turn * y }
plane { y, 0 pigment { rgb 1 } finish { diffuse 1 } }
box { <-0.5, 0, -0.5>, <0.5, 2, 0.5> pigment { rgb 0 } }  // black: only its shadow shows
