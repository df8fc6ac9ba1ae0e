#version 330 core
// ossid-sim vertex shader: like pyrender's mesh.vert, but transforms normals with the
// rotation part of the model matrix instead of a per-vertex matrix inverse (exact for the
// rigid, unscaled poses we render; saves a 4x4 inverse per vertex on the CPU rasteriser).
layout(location = 0) in vec3 position;
#ifdef NORMAL_LOC
layout(location = NORMAL_LOC) in vec3 normal;
#endif
#ifdef TEXCOORD_0_LOC
layout(location = TEXCOORD_0_LOC) in vec2 texcoord_0;
#endif
#ifdef COLOR_0_LOC
layout(location = COLOR_0_LOC) in vec4 color_0;
#endif
layout(location = INST_M_LOC) in mat4 inst_m;

uniform mat4 M;
uniform mat4 V;
uniform mat4 P;

out vec3 frag_position;
#ifdef NORMAL_LOC
out vec3 frag_normal;
#endif
#ifdef TEXCOORD_0_LOC
out vec2 uv_0;
#endif
#ifdef COLOR_0_LOC
out vec4 color_multiplier;
#endif

void main()
{
    mat4 MI = M * inst_m;
    // Same expression, same rounding as pyrender's segmentation and depth shaders, so the
    // shaded pass and the mask passes cover exactly the same pixels.
    mat4 light_matrix = P * V;
    gl_Position = light_matrix * M * inst_m * vec4(position, 1.0);
    frag_position = vec3(MI * vec4(position, 1.0));
#ifdef NORMAL_LOC
    frag_normal = normalize(mat3(MI) * normal);
#endif
#ifdef TEXCOORD_0_LOC
    uv_0 = texcoord_0;
#endif
#ifdef COLOR_0_LOC
    color_multiplier = color_0;
#endif
}
