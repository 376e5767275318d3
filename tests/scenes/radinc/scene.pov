// Radiosity settings kept in an include that is included inside global_settings,
// and a #version without its semicolon.
#version 3.7
global_settings {
  assumed_gamma 1
  #include "rad.inc"
}
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
light_source { <2, 4, -3> color rgb 1 }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb 0.7 } radiosity { importance 1 } }
plane { y, 0 pigment { rgb 0.6 } }
