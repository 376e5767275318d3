// A daylight scene whose sun's light_source holds directives (a common idiom): the area light
// only when AreaLight is on, and a colour chosen by #ifdef.  POV-Ray decides the branches.
#version 3.7;
global_settings { assumed_gamma 1 }
#declare AreaLight = on;
#declare Warm = 1;
camera { location <0, 6, -6> look_at <0, 0, 0> angle 60 }
light_source { <0, 0, -10000>
  #ifdef (Warm) color rgb <1, 0.9, 0.8> #else color rgb 1 #end
  #if (AreaLight = on)
    area_light <1745, 0, 0>, <0, 1745, 0>, 3, 3 adaptive 1 circular orient
  #end
  rotate <50, 30, 0> }
plane { y, 0 pigment { rgb 1 } finish { diffuse 1 } }
box { <-0.5, 0, -0.5>, <0.5, 2, 0.5> pigment { rgb 0 } }  // black: only its shadow shows
