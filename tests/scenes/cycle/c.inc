#ifndef (C_INC)
#declare C_INC = 1;
#include "b.inc"
light_source { <1, 3, -2> color rgb 1 }
#end
