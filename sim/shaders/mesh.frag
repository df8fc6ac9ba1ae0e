#version 330 core
// ossid-sim fast shading: Lambert diffuse + Blinn-Phong specular, base-colour texture,
// ambient and point/directional lights. Replaces pyrender's PBR mesh.frag (same uniforms)
// because PBR costs ~1.4x more per fragment on a CPU rasteriser (llvmpipe).
struct PointLight { vec3 color; float intensity; float range; vec3 position; };
struct DirectionalLight { vec3 color; float intensity; vec3 direction; };
struct Material {
    vec3 emissive_factor;
    vec4 base_color_factor;
    float metallic_factor;
    float roughness_factor;
#ifdef HAS_BASE_COLOR_TEX
    sampler2D base_color_texture;
#endif
};
uniform Material material;
uniform PointLight point_lights[MAX_POINT_LIGHTS];
uniform int n_point_lights;
uniform DirectionalLight directional_lights[MAX_DIRECTIONAL_LIGHTS];
uniform int n_directional_lights;
uniform vec3 cam_pos;
uniform vec3 ambient_light;
in vec3 frag_position;
#ifdef NORMAL_LOC
in vec3 frag_normal;
#endif
#ifdef TEXCOORD_0_LOC
in vec2 uv_0;
#endif
#ifdef COLOR_0_LOC
in vec4 color_multiplier;
#endif
out vec4 frag_color;
void main()
{
    vec4 base = material.base_color_factor;
#ifdef HAS_BASE_COLOR_TEX
    base = base * pow(max(texture(material.base_color_texture, uv_0), vec4(1e-6)), vec4(2.2));
#endif
#ifdef COLOR_0_LOC
    base *= color_multiplier;
#endif
#ifdef NORMAL_LOC
    vec3 n = normalize(frag_normal);
#else
    vec3 n = normalize(cross(dFdx(frag_position), dFdy(frag_position)));
#endif
    vec3 v = normalize(cam_pos - frag_position);
    if (dot(n, v) < 0.0) n = -n;
    float r2 = max(material.roughness_factor * material.roughness_factor, 0.03);
    float shininess = 2.0 / (r2 * r2) - 2.0;
    // pow(x, s) is evaluated as exp2(s * log2(x)); at x == 0 llvmpipe's result was not
    // reproducible from run to run (a pixel now and then off by one grey level), so the base
    // of every pow below is kept strictly positive.
    float ks = 0.04;
    vec3 color = base.rgb * ambient_light;
    for (int i = 0; i < n_point_lights; i++) {
        vec3 d = point_lights[i].position - frag_position;
        float dist2 = dot(d, d);
        vec3 l = d * inversesqrt(dist2);
        vec3 radiance = point_lights[i].color * point_lights[i].intensity / dist2;
        float nl = max(dot(n, l), 0.0);
        vec3 h = normalize(l + v);
        color += radiance * nl * (base.rgb / 3.14159265 + ks * pow(clamp(dot(n, h), 1e-3, 1.0), shininess));
    }
    for (int i = 0; i < n_directional_lights; i++) {
        vec3 l = -normalize(directional_lights[i].direction);
        vec3 radiance = directional_lights[i].color * directional_lights[i].intensity;
        float nl = max(dot(n, l), 0.0);
        vec3 h = normalize(l + v);
        color += radiance * nl * (base.rgb / 3.14159265 + ks * pow(clamp(dot(n, h), 1e-3, 1.0), shininess));
    }
    color += material.emissive_factor;
    frag_color = clamp(vec4(pow(max(color, vec3(1e-6)), vec3(1.0 / 2.2)), base.a), 0.0, 1.0);
}
