// The input speech animation (method.md, Inputs 1): a glTF 2.0 file (.glb or
// .gltf) with a face mesh whose lips move (morph targets and/or a skinned
// jaw, head motion through node transforms), plus the landmark vertex indices
// from a sidecar JSON or the glTF extras.
//
// Landmarks JSON (sidecar file, or the object "innermouth_landmarks" in the
// extras of the mesh or of a node that instantiates it):
//   {"format": "innermouth-landmarks", "version": 1, "mesh": 0,
//    "ans": i, "chin": i, "eye_left": i, "eye_right": i, "inner_lip": [i, ...]}
// Indices are vertices of mesh `mesh`, counted over its primitives in order
// (primitive 1's first vertex follows primitive 0's last). eye_left is the
// subject's left eye (+X in glTF). inner_lip is the inner lip contour as an
// ordered loop of at least 8 distinct vertices, without repeating the first.
//
// The animation is the file's first animation; frames are sampled at 30 fps
// from t = 0: frames = round(duration * 30) + 1, duration = the latest
// keyframe time over all its samplers. Positions are evaluated on the CPU
// exactly as glTF specifies (morph targets, then skinning, or the node's
// world transform for an unskinned mesh): the reference for a vertex shader.
#pragma once
#include <array>
#include <cstdint>
#include <filesystem>
#include <glm/glm.hpp>
#include <string>
#include <vector>

#include "core/image.h"

namespace im {

constexpr int kAnimationFps = 30;

struct LandmarkIndices {
  int mesh = 0;
  uint32_t ans = 0, chin = 0, eye_left = 0, eye_right = 0;
  std::vector<uint32_t> inner_lip;
};

// World-space landmark positions of one frame (metres in glTF's units).
struct Landmarks {
  glm::vec3 ans{0}, chin{0}, eye_left{0}, eye_right{0};
  std::vector<glm::vec3> inner_lip;
};

class Animation {
 public:
  int frames() const { return frames_; }
  int fps() const { return kAnimationFps; }
  size_t vertex_count() const { return base_.size(); }
  const std::string& source() const { return source_; }

  // Triangle list (3 indices a triangle) into the vertices, all primitives.
  const std::vector<uint32_t>& triangles() const { return tris_; }
  // Base-colour texture coordinates (glTF convention: v down the image); zeros if absent.
  const std::vector<glm::vec2>& uvs() const { return uvs_; }
  // Base-colour texture (empty when the material has none) and factor.
  const Rgba8Image& texture() const { return texture_; }
  glm::vec4 base_color_factor() const { return base_color_factor_; }
  const LandmarkIndices& landmark_indices() const { return lm_; }

  // Mesh data for a GPU evaluation (the same inputs the CPU reference uses).
  const std::vector<glm::vec3>& base_positions() const { return base_; }
  const std::vector<std::vector<glm::vec3>>& morph_targets() const { return targets_; }
  const std::vector<std::string>& target_names() const { return target_names_; }
  bool skinned() const { return skinned_; }
  const std::vector<glm::uvec4>& joints() const { return joints_; }
  const std::vector<glm::vec4>& weights() const { return weights_; }

  // Per-frame evaluation. Frames outside [0, frames) are clamped.
  std::vector<float> morph_weights(int frame) const;
  // Skinned: one matrix per joint (global joint transform * inverse bind
  // matrix). Unskinned: one matrix, the mesh node's world transform.
  std::vector<glm::mat4> joint_matrices(int frame) const;
  // World-space vertex positions.
  std::vector<glm::vec3> positions(int frame) const;
  Landmarks landmarks(int frame) const;
  // World transform of a node (by glTF index) at a frame.
  glm::mat4 node_world(int node, int frame) const;

  // The glTF camera: the first node with a perspective camera. Its world
  // transform (camera looks down its local -Z, +Y up) at a frame, the
  // vertical field of view (radians), znear, zfar and the aspect ratio (0:
  // not given). has_camera() false: the file has none. The preview renders
  // with the output's aspect ratio (the file's is reported only).
  bool has_camera() const { return camera_node_ >= 0; }
  glm::mat4 camera_world(int frame) const { return node_world(camera_node_, frame); }
  float camera_yfov() const { return camera_yfov_; }
  float camera_znear() const { return camera_znear_; }
  float camera_aspect() const { return camera_aspect_; }
  float camera_zfar() const { return camera_zfar_; }  // 0: none given (infinite)

  // Area (m^2) of the inner lip polygon projected on the head's frontal
  // plane: spanned by the eye axis (right -> left eye) and the direction from
  // the chin to the eyes, made orthogonal to it. Self-overlapping parts count
  // with their sign (shoelace), so zero means closed.
  float mouth_open_area(int frame) const;
  // Head yaw (degrees) from the eye landmarks: the angle of the eye axis in
  // the world X-Z plane; positive when the face turns toward +X.
  float head_yaw_deg(int frame) const;

  // --- internals filled by load_animation ---
  struct Node {
    int parent = -1;
    glm::vec3 t{0};
    glm::vec4 r{0, 0, 0, 1};  // x, y, z, w
    glm::vec3 s{1};
    bool has_matrix = false;
    glm::mat4 matrix{1};
    std::vector<float> weights;  // default morph weights when this node holds the mesh
  };
  struct Channel {
    int node = -1;
    int path = 0;  // 0 translation, 1 rotation, 2 scale, 3 weights
    int interp = 0;  // 0 LINEAR, 1 STEP, 2 CUBICSPLINE
    std::vector<float> in;
    std::vector<float> out;
    int comps = 0;  // values per key (per element for CUBICSPLINE: in/out tangents triple it)
  };

 private:
  friend Animation load_animation_bytes(std::vector<unsigned char>, const std::filesystem::path&,
                                        const std::filesystem::path&);
  std::vector<Node> local_pose(int frame) const;
  glm::mat4 world_of(const std::vector<Node>& pose, int node) const;
  glm::vec3 vertex(uint32_t i, const std::vector<float>& w, const std::vector<glm::mat4>& m) const;

  std::string source_;
  int frames_ = 0;
  std::vector<glm::vec3> base_;
  std::vector<std::vector<glm::vec3>> targets_;
  std::vector<std::string> target_names_;
  std::vector<glm::vec2> uvs_;
  std::vector<uint32_t> tris_;
  std::vector<glm::uvec4> joints_;
  std::vector<glm::vec4> weights_;
  bool skinned_ = false;
  std::vector<int> skin_joints_;
  std::vector<glm::mat4> ibm_;
  int mesh_node_ = -1;
  std::vector<Node> nodes_;
  std::vector<Channel> channels_;
  int camera_node_ = -1;
  float camera_yfov_ = 0, camera_znear_ = 0, camera_aspect_ = 0, camera_zfar_ = 0;
  Rgba8Image texture_;
  glm::vec4 base_color_factor_{1};
  LandmarkIndices lm_;
};

// Loads and checks the animation. `landmarks_json` may be empty: the
// landmarks are then read from the glTF extras. Throws InputError "FILE:
// FIELD: what was expected" (one line) for a missing or corrupt file, a file
// that is not glTF 2.0, no mesh or no POSITION, missing, unknown or
// ill-typed landmark keys, indices out of range, an inner lip of fewer than 8
// or repeated vertices, no animation, non-finite numbers, or an image larger
// than kMaxImageSide a side / kMaxImagePixels (checked from its header, before
// decoding).
Animation load_animation(const std::filesystem::path& glb_or_gltf, const std::filesystem::path& landmarks_json);
// The same from the file's bytes already in memory (the fuzz harness):
// `path` names it in messages and its folder is where uris are looked up.
Animation load_animation_bytes(std::vector<unsigned char> bytes, const std::filesystem::path& path,
                               const std::filesystem::path& landmarks_json);

}  // namespace im
