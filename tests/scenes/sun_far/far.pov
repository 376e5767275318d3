// A far point sun: a literal location 6000 units away (the camera is 8 from the origin).
#version 3.7;
global_settings { assumed_gamma 1 }
camera { location <0, 6, -6> look_at <0, 0, 0> angle 60 }
light_source { <-2000, 5000, -3000> color rgb <0.9, 0.95, 1> }
plane { y, 0 pigment { rgb 1 } finish { diffuse 1 } }
box { <-0.5, 0, -0.5>, <0.5, 2, 0.5> pigment { rgb 0 } }  // black: only its shadow shows
