// A soft far sun: an area_light 10 degrees across, circular, orient, adaptive, and jitter (dropped).
#version 3.7;
global_settings { assumed_gamma 1 }
camera { location <0, 6, -6> look_at <0, 0, 0> angle 60 }
#declare Sun_Distance = 10000;
light_source { <0, 0, -Sun_Distance> color rgb 1
  area_light <2 * Sun_Distance * tan(radians(5)), 0, 0>, <0, 2 * Sun_Distance * tan(radians(5)), 0>, 5, 5
  adaptive 1 jitter circular orient
  rotate <50, 30, 0> }
plane { y, 0 pigment { rgb 1 } finish { diffuse 1 } }
box { <-0.5, 0, -0.5>, <0.5, 2, 0.5> pigment { rgb 0 } }  // black: only its shadow shows
