// A parallel sun with a warm tint, plus a near lamp (not a sun); y up, north +z.
#version 3.7;
global_settings { assumed_gamma 1 }
camera { location <0, 6, -6> look_at <0, 0, 0> angle 60 }
light_source { <-0.4, 1, -0.6> * 10 color rgb <1, 0.8, 0.6> parallel point_at <0, 0, 0> }
light_source { <0, 3, 2> color rgb 0.2 }
plane { y, 0 pigment { rgb 1 } finish { diffuse 1 } }
box { <-0.5, 0, -0.5>, <0.5, 2, 0.5> pigment { rgb 0 } }  // black: only its shadow shows
