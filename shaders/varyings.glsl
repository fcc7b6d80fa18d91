// Vertex -> fragment interface for each shading mode. INTERP_SCREEN selects screen-space linear
// interpolation (the seed's Gouraud scanline formulas); the default is perspective-correct.
#if defined(INTERP_SCREEN)
#define INTERP noperspective
#else
#define INTERP smooth
#endif

#if defined(SHADING_PHONG)
layout(location = 0) INTERP VARYING vec3 v_world;
layout(location = 1) INTERP VARYING vec3 v_normal;
#elif defined(SHADING_GOURAUD)
layout(location = 0) INTERP VARYING vec4 v_front;
layout(location = 1) INTERP VARYING vec4 v_back;
#elif defined(SHADING_FLAT)
layout(location = 0) flat VARYING vec4 v_front;
layout(location = 1) flat VARYING vec4 v_back;
#endif
