// The counting idiom of POV-Ray's meshcam_persp_demo.pov: a #declare'd counter stepped with
// #local in the main file, outside any macro.  There #local means #declare; in an included
// copy it would make a new local ("Cannot assign uninitialized identifier").
#version 3.7;
global_settings { assumed_gamma 1 }

#macro Spheres(N)
  #local k = 0;          // a macro's own #local: stays local
  #while (k < N)
    sphere { <k - 1, 0.3, 0>, 0.3 pigment { rgb <0.8, 0.7, 0.6> } }
    #local k = k + 1;
  #end
#end

camera { location <0, 1.5, -4> look_at <0, 0.4, 0> }
light_source { <3, 5, -3> rgb 1 }

#declare i = 0;
#while (i < 3)
  box { <i - 1.4, 0, 1>, <i - 0.6, 0.6 + 0.2 * i, 1.8> pigment { rgb 0.7 } }
  #local i = i + 1;
#end
#if (i = 3)
  #local level = 0;
#end
Spheres(3)
plane { y, 0 pigment { rgb 0.5 } translate level * y }
