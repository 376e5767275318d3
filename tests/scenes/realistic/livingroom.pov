// A "real" scene: standard includes and textures, rad_def.inc radiosity, loops that make
// lights, arrays, functions, a switch, a light_group, area and spot lights.
#version 3.7;
#include "colors.inc"
#include "textures.inc"
#include "woods.inc"
#include "rad_def.inc"

#declare Quality = 1;
#declare Lamp_Count = 3;

global_settings {
  assumed_gamma 1.0
  max_trace_level 6
  #if (Quality > 0)
    radiosity { Rad_Settings(Radiosity_Fast, off, off) }
  #end
}

#declare Heights = array[3] { 1.8, 2.0, 2.2 };
#declare Wave = function(x, y, z) { 0.1 * sin(4 * x) + y };

camera {
  location <0.5, 1.4, -3.5>
  look_at <0, 0.8, 0>
  right x * image_width / image_height
  angle 60
}

// a row of ceiling lamps, made by a loop
#declare I = 0;
#while (I < Lamp_Count)
  light_source {
    <-1 + I, Heights[I], -0.5>
    color rgb <1, 0.9, 0.7> * 0.4
    area_light x * 0.2, z * 0.2, 2, 2 adaptive 0 jitter
    fade_distance 2 fade_power 2
  }
  #declare I = I + 1;
#end

#switch (Quality)
  #case (0)
    background { color Gray20 }
  #break
  #else
    sky_sphere {
      pigment { gradient y color_map { [0 color White] [1 color rgb <0.3, 0.5, 0.9>] } }
    }
#end

light_group {
  light_source { <0, 3, 0> color rgb 0.3 spotlight point_at <0, 0, 0> radius 20 falloff 30 }
  sphere { <0.8, 0.3, 0.3>, 0.3 texture { T_Wood1 } }
  global_lights on
}

#for (J, 0, 2)
  box { <-0.2, 0, -0.2>, <0.2, 0.4 + J * 0.2, 0.2>
    pigment { checker color White color Black scale 0.1 }
    finish { specular 0.3 #if (J = 1) emission 0.5 #end }
    translate <-1 + J, 0, 1> }
#end

isosurface {
  function { Wave(x, y, z) }
  contained_by { box { <-2, -0.1, -2>, <2, 0.1, 2> } }
  max_gradient 4
  pigment { color rgb 0.7 }
}
text { ttf "timrom.ttf" "{povsky}" 0.05, 0 pigment { Red } scale 0.25 translate <-0.6, 1.6, 0.5> }
