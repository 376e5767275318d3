// No light_source: a glowing panel lights the scene (emission), another finish has emission 0.
#version 3.7;
global_settings { assumed_gamma 1 radiosity { count 20 recursion_limit 1 } }
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
#declare Glow = finish { emission 2 diffuse 0 }
box { <-0.8, 1.4, -0.8>, <0.8, 1.5, 0.8> pigment { rgb 1 } finish { Glow } }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb 0.7 } finish { emission 0 diffuse 0.8 } }
plane { y, 0 pigment { rgb 0.6 } }
