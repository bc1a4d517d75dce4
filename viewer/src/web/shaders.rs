//! The one shader pair everything is drawn with: GPU skinning from a bone
//! texture (a rigid mesh or the terrain is a one-matrix "skin"), base
//! colour × texture, a sun and a sky light, and a metre grid on the
//! terrain so distance and slope read at a glance.

pub const VERTEX: &str = r#"#version 300 es
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in vec4 a_joints;
layout(location = 4) in vec4 a_weights;
uniform mat4 u_view_projection;
uniform highp sampler2D u_bones;
uniform int u_row;
out vec3 v_normal;
out vec2 v_uv;
out vec3 v_world;

mat4 bone(float slot) {
    int x = int(slot + 0.5) * 4;
    return mat4(
        texelFetch(u_bones, ivec2(x, u_row), 0),
        texelFetch(u_bones, ivec2(x + 1, u_row), 0),
        texelFetch(u_bones, ivec2(x + 2, u_row), 0),
        texelFetch(u_bones, ivec2(x + 3, u_row), 0));
}

void main() {
    mat4 m = a_weights.x * bone(a_joints.x);
    if (a_weights.y > 0.0) m += a_weights.y * bone(a_joints.y);
    if (a_weights.z > 0.0) m += a_weights.z * bone(a_joints.z);
    if (a_weights.w > 0.0) m += a_weights.w * bone(a_joints.w);
    vec4 world = m * vec4(a_position, 1.0);
    v_world = world.xyz;
    v_normal = mat3(m) * a_normal;
    v_uv = a_uv;
    gl_Position = u_view_projection * world;
}
"#;

pub const FRAGMENT: &str = r#"#version 300 es
precision highp float;
in vec3 v_normal;
in vec2 v_uv;
in vec3 v_world;
uniform vec4 u_color;
uniform sampler2D u_texture;
uniform int u_grid;
uniform vec3 u_eye;
out vec4 o_color;

void main() {
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) n = -n;
    vec4 base = u_color * texture(u_texture, v_uv);
    if (u_grid == 1) {
        vec2 g = abs(fract(v_uv + 0.5) - 0.5) / max(fwidth(v_uv), vec2(1e-4));
        float line = 1.0 - min(min(g.x, g.y), 1.0);
        base.rgb = mix(base.rgb, base.rgb * 0.6, line);
    }
    vec3 sun = normalize(vec3(0.45, 0.8, 0.35));
    float diffuse = max(dot(n, sun), 0.0);
    float sky = 0.5 + 0.5 * n.y;
    vec3 c = base.rgb * (0.18 + 0.22 * sky + 0.7 * diffuse);
    float fog = clamp((length(v_world - u_eye) - 25.0) / 60.0, 0.0, 1.0);
    c = mix(c, vec3(0.342, 0.479, 0.637), fog); // the clear colour, linear
    o_color = vec4(pow(c, vec3(1.0 / 2.2)), 1.0);
}
"#;
