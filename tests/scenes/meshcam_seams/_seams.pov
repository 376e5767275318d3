// The shape of POV-Ray's mesh_camera/baking_repair_seams.pov: no camera statement, a
// Screen_Plane (screen.inc) over the whole view whose texture only glows.  The room behind
// it would see the sky; the picture in front of the camera never does.
#version 3.7;
global_settings { assumed_gamma 1 }

plane { y, -1 pigment { rgb 0.8 } }
sphere { <0, 0, 5>, 1 pigment { rgb 0.6 } }

#declare Picture = texture {
  pigment { rgb <0.4, 0.5, 0.6> }
  finish { emission 1 diffuse 0 ambient 0 }
}

#include "screen.inc"
object { Screen_Plane(texture { Picture }, 1, <0, 0, 0>, <1, 1, 0>) }
