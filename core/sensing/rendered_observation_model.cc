#include "pto/core/sensing/rendered_observation_model.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

#include "pto/core/base/check.h"
#include "pto/core/sensing/sensor_pose.h"

#if defined(__SANITIZE_ADDRESS__)
// OSMesa (Mesa 22) keeps a small record (about 200 bytes) per context's framebuffer that
// OSMesaDestroyContext never frees; LeakSanitizer would fail every binary that renders.
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }
#endif
#if defined(__SANITIZE_THREAD__)
// llvmpipe's rasterizer threads hand the image over with Mesa's own futex-based primitives, which
// ThreadSanitizer cannot see.
extern "C" const char* __tsan_default_suppressions() { return "race:libOSMesa.so\n"; }
#endif

namespace pto::core {
namespace {

constexpr int kCylinderSegments = 24;
constexpr int kSphereStacks = 12;
constexpr int kSphereSlices = 24;
constexpr std::uint32_t kStaticColour = 0xFFFFFFu;  // pass 1: id 0 is the empty background
constexpr int kProbeBitsPerPass = 32;                 // pass 2: one RGBA bit per probe

/// Triangles (three points each) of a shape in its own frame.
std::vector<Eigen::Vector3d> tessellate(const Shape& shape) {
  std::vector<Eigen::Vector3d> t;
  auto quad = [&t](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                   const Eigen::Vector3d& d) {
    t.insert(t.end(), {a, b, c, a, c, d});
  };
  switch (shape.type) {
    case ShapeType::kBox: {
      const Eigen::Vector3d h = 0.5 * shape.size;
      auto v = [&h](int c) {
        return Eigen::Vector3d((c & 1) ? h.x() : -h.x(), (c & 2) ? h.y() : -h.y(),
                               (c & 4) ? h.z() : -h.z());
      };
      quad(v(0), v(1), v(3), v(2));  // z-
      quad(v(4), v(5), v(7), v(6));  // z+
      quad(v(0), v(1), v(5), v(4));  // y-
      quad(v(2), v(3), v(7), v(6));  // y+
      quad(v(0), v(2), v(6), v(4));  // x-
      quad(v(1), v(3), v(7), v(5));  // x+
      break;
    }
    case ShapeType::kCylinder: {
      const double r = shape.radius;
      const double hz = 0.5 * shape.length;
      for (int i = 0; i < kCylinderSegments; ++i) {
        const double a0 = 2.0 * M_PI * i / kCylinderSegments;
        const double a1 = 2.0 * M_PI * (i + 1) / kCylinderSegments;
        const Eigen::Vector3d p0(r * std::cos(a0), r * std::sin(a0), 0.0);
        const Eigen::Vector3d p1(r * std::cos(a1), r * std::sin(a1), 0.0);
        const Eigen::Vector3d up(0, 0, hz);
        quad(p0 - up, p1 - up, p1 + up, p0 + up);
        t.insert(t.end(), {-up, p0 - up, p1 - up, up, p0 + up, p1 + up});
      }
      break;
    }
    case ShapeType::kSphere: {
      const double r = shape.radius;
      auto p = [r](int stack, int slice) {
        const double theta = M_PI * stack / kSphereStacks;  // from the north pole
        const double phi = 2.0 * M_PI * slice / kSphereSlices;
        return Eigen::Vector3d(r * std::sin(theta) * std::cos(phi),
                               r * std::sin(theta) * std::sin(phi), r * std::cos(theta));
      };
      for (int i = 0; i < kSphereStacks; ++i) {
        for (int j = 0; j < kSphereSlices; ++j) quad(p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
      }
      break;
    }
  }
  return t;
}

void setColour(std::uint32_t c) {
  glColor4ub(static_cast<GLubyte>(c & 0xFFu), static_cast<GLubyte>((c >> 8) & 0xFFu),
             static_cast<GLubyte>((c >> 16) & 0xFFu), static_cast<GLubyte>((c >> 24) & 0xFFu));
}

std::uint32_t pixelAt(const std::vector<std::uint8_t>& buffer, int i) {
  const std::uint8_t* p = &buffer[4 * static_cast<std::size_t>(i)];
  return std::uint32_t{p[0]} | (std::uint32_t{p[1]} << 8) | (std::uint32_t{p[2]} << 16) |
         (std::uint32_t{p[3]} << 24);
}

/// The face rotations of a cube map (lens frame in the sensor frame): +x, +y, -x, -y, +z, -z.
std::vector<Eigen::Isometry3d> cubeFaces() {
  std::vector<Eigen::Isometry3d> faces;
  for (int k = 0; k < 4; ++k) {
    faces.emplace_back(Eigen::AngleAxisd(0.5 * M_PI * k, Eigen::Vector3d::UnitZ()));
  }
  faces.emplace_back(Eigen::AngleAxisd(-0.5 * M_PI, Eigen::Vector3d::UnitY()));
  faces.emplace_back(Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitY()));
  return faces;
}

// Range lenses: the fragment's Euclidean distance from the eye (eye coordinates are a rotation
// of the sensor frame) against the range. Beyond max_distance: dropped. Nearer than
// min_distance: an occluder of the static colour (pass 1) or dropped (pass 2, probes).
constexpr const char* kRangeVertexShader = R"(#version 120
varying vec3 eye;
void main() {
  eye = (gl_ModelViewMatrix * gl_Vertex).xyz;
  gl_FrontColor = gl_Color;
  gl_Position = ftransform();
}
)";
constexpr const char* kRangeFragmentShader = R"(#version 120
varying vec3 eye;
uniform float min_distance;
uniform float max_distance;
uniform int probes;
void main() {
  float d = length(eye);
  if (d > max_distance) discard;
  if (d < min_distance) {
    if (probes != 0) discard;
    gl_FragColor = vec4(1.0, 1.0, 1.0, 1.0);
    return;
  }
  gl_FragColor = gl_Color;
}
)";
// Near plane of a range lens, metres (nearer fragments are clipped).
constexpr double kRangeNear = 0.01;

GLuint compileShader(GLenum kind, const char* source) {
  const GLuint shader = glCreateShader(kind);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[1024] = {};
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    throw std::runtime_error(std::string("RenderedObservationModel: shader: ") + log);
  }
  return shader;
}

}  // namespace

struct RenderedObservationModel::Mesh {
  std::vector<float> vertices;  ///< x, y, z of each triangle corner, world frame
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

struct RenderedObservationModel::ObjectInfo {
  std::vector<std::vector<int>> state_meshes;  ///< per state, indices into meshes_
  int probe_mesh = -1;
};

struct RenderedObservationModel::Context {
  OSMesaContext gl = nullptr;
  std::vector<std::uint8_t> buffer;  ///< RGBA, row 0 at the bottom
  int width = 0;                     ///< the size it was last made current with
  int height = 0;
  GLuint range_program = 0;          ///< 0 until a range lens renders
  GLint min_distance = -1;           ///< its uniforms
  GLint max_distance = -1;
  GLint probes = -1;
};

// One perspective image of one sensor: a camera's image, or one face of a range sensor's cube
// map (then `range`: fragments outside [min_distance, max_distance] are handled by the program).
struct RenderedObservationModel::Lens {
  int sensor = 0;
  Eigen::Isometry3d rotation = Eigen::Isometry3d::Identity();  ///< lens frame in sensor frame
  int width = 0;
  int height = 0;
  double tan_h = 0.0;
  double tan_v = 0.0;
  double near = 0.0;
  double far = 0.0;
  bool range = false;
  double min_distance = 0.0;
  double max_distance = std::numeric_limits<double>::infinity();
};

struct RenderedObservationModel::SensorInfo {
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();
  int min_pixels = 0;
  int first_lens = 0;
  int lens_count = 0;
};

// What of the scene a lens can see: the objects whose probe is in the frustum, those with
// solids in it (the occluders; per state, whether it has any), and the union of both (relevant).
struct RenderedObservationModel::View {
  std::vector<int> probe_objects;
  std::vector<int> occluders;
  std::vector<std::vector<char>> state_in_view;
  std::vector<char> relevant;
};

struct RenderedObservationModel::Counts {
  std::vector<int> solid;  ///< per object, pixels showing its solids
  std::vector<int> probe;  ///< per object, unoccluded pixels of its probe volume
};

void RenderedObservationModel::addLenses(int s, const Sensor& sensor) {
  SensorInfo info;
  info.mount = sensor.mount().isometry();
  info.first_lens = static_cast<int>(lenses_.size());
  if (sensor.type == SensorType::kCamera) {
    const Camera& camera = sensor.camera;
    Lens lens;
    lens.sensor = s;
    lens.width = camera.width;
    lens.height = camera.height;
    lens.tan_h = std::tan(0.5 * camera.horizontal_fov_deg * M_PI / 180.0);
    lens.tan_v = lens.tan_h * static_cast<double>(camera.height) / static_cast<double>(camera.width);
    lens.near = camera.near;
    lens.far = camera.far;
    lenses_.push_back(lens);
    info.min_pixels = camera.min_pixels;
  } else {
    for (const Eigen::Isometry3d& face : cubeFaces()) {
      Lens lens;
      lens.sensor = s;
      lens.rotation = face;
      lens.width = kRangeFacePixels;
      lens.height = kRangeFacePixels;
      lens.tan_h = 1.0;
      lens.tan_v = 1.0;
      lens.near = kRangeNear;
      lens.far = std::sqrt(3.0) * sensor.range.max_range * 1.01;  // the face's corners reach it
      lens.range = true;
      lens.min_distance = sensor.range.min_range;
      lens.max_distance = sensor.range.max_range;
      lenses_.push_back(lens);
    }
    info.min_pixels = kRangeMinPixels;
  }
  info.lens_count = static_cast<int>(lenses_.size()) - info.first_lens;
  sensors_.push_back(info);
}

RenderedObservationModel::RenderedObservationModel(const Scene& scene,
                                                   const HypothesisSpace& hypotheses)
    : hypotheses_(hypotheses) {
  const std::vector<Sensor> sensors = robotSensors(scene.robot);
  for (std::size_t s = 0; s < sensors.size(); ++s) addLenses(static_cast<int>(s), sensors[s]);
  for (const auto& solid : scene.obstacles) {
    if (solid.occludes) static_meshes_.push_back(addMesh(solid.shape, solid.pose.isometry()));
  }
  for (const auto& obj : scene.objects) {
    ObjectInfo info;
    Eigen::AlignedBox3d box;  // world-aligned box of all state solids (the default probe)
    for (const auto& st : obj.states) {
      std::vector<int> ids;
      for (const auto& solid : st.solids) {
        const Eigen::Isometry3d pose = solid.pose.isometry();
        // A see-through solid is not drawn: the state is then observed through the probe.
        if (solid.occludes) ids.push_back(addMesh(solid.shape, pose));
        const Eigen::Vector3d h = halfExtents(solid.shape);
        for (int c = 0; c < 8; ++c) {
          box.extend(pose * Eigen::Vector3d((c & 1) ? h.x() : -h.x(), (c & 2) ? h.y() : -h.y(),
                                            (c & 4) ? h.z() : -h.z()));
        }
      }
      info.state_meshes.push_back(std::move(ids));
    }
    if (obj.probe) {
      info.probe_mesh = addMesh(obj.probe->shape, obj.probe->pose.isometry());
    } else {
      PTO_DEMAND(!box.isEmpty());  // validation requires geometry or a probe
      Shape shape;
      shape.type = ShapeType::kBox;
      shape.size = box.sizes();
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.translation() = box.center();
      info.probe_mesh = addMesh(shape, pose);
    }
    objects_.push_back(std::move(info));
  }
}

RenderedObservationModel::~RenderedObservationModel() {
  if (context_ && context_->gl) {
    // The range program goes with the context (it may not be current on this thread).
    if (OSMesaGetCurrentContext() == context_->gl) {
      OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
    }
    OSMesaDestroyContext(context_->gl);
  }
}

int RenderedObservationModel::addMesh(const Shape& shape, const Eigen::Isometry3d& pose) {
  Mesh m;
  Eigen::AlignedBox3d box;
  std::vector<Eigen::Vector3d> world;
  for (const auto& p : tessellate(shape)) {
    world.push_back(pose * p);
    box.extend(world.back());
  }
  m.centre = box.center();
  for (const auto& p : world) {
    m.radius = std::max(m.radius, (p - m.centre).norm());
    for (int k = 0; k < 3; ++k) m.vertices.push_back(static_cast<float>(p[k]));
  }
  meshes_.push_back(std::move(m));
  return static_cast<int>(meshes_.size()) - 1;
}

int RenderedObservationModel::lensCount() const { return static_cast<int>(lenses_.size()); }

int RenderedObservationModel::lensSensor(int lens) const { return lenses_[lens].sensor; }

int RenderedObservationModel::minPixels(int s) const { return sensors_[s].min_pixels; }

Eigen::Isometry3d RenderedObservationModel::cameraPose(double x, double y, double yaw) const {
  return sensorPose(x, y, yaw, sensors_[0].mount);
}

void RenderedObservationModel::makeCurrent(int width, int height) {
  if (!context_) {
    auto ctx = std::make_unique<Context>();
    ctx->gl = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
    if (!ctx->gl) throw std::runtime_error("RenderedObservationModel: OSMesaCreateContextExt failed");
    std::size_t pixels = 0;
    for (const Lens& lens : lenses_) {
      pixels = std::max(pixels, static_cast<std::size_t>(lens.width) * lens.height);
    }
    ctx->buffer.assign(4 * pixels, 0);
    context_ = std::move(ctx);
  }
  if (OSMesaGetCurrentContext() == context_->gl && context_->width == width &&
      context_->height == height) {
    return;
  }
  if (!OSMesaMakeCurrent(context_->gl, context_->buffer.data(), GL_UNSIGNED_BYTE, width, height)) {
    throw std::runtime_error("RenderedObservationModel: OSMesaMakeCurrent failed");
  }
  context_->width = width;
  context_->height = height;
}

void RenderedObservationModel::useRangeProgram(const Lens& lens, bool probes) {
  Context& ctx = *context_;
  if (ctx.range_program == 0) {
    const GLuint program = glCreateProgram();
    const GLuint vertex = compileShader(GL_VERTEX_SHADER, kRangeVertexShader);
    const GLuint fragment = compileShader(GL_FRAGMENT_SHADER, kRangeFragmentShader);
    glAttachShader(program, vertex);
    glAttachShader(program, fragment);
    glLinkProgram(program);
    glDeleteShader(vertex);
    glDeleteShader(fragment);
    GLint ok = GL_FALSE;
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (ok != GL_TRUE) throw std::runtime_error("RenderedObservationModel: shader link failed");
    ctx.range_program = program;
    ctx.min_distance = glGetUniformLocation(program, "min_distance");
    ctx.max_distance = glGetUniformLocation(program, "max_distance");
    ctx.probes = glGetUniformLocation(program, "probes");
  }
  glUseProgram(ctx.range_program);
  glUniform1f(ctx.min_distance, static_cast<GLfloat>(lens.min_distance));
  glUniform1f(ctx.max_distance, static_cast<GLfloat>(lens.max_distance));
  glUniform1i(ctx.probes, probes ? 1 : 0);
}

bool RenderedObservationModel::inFrustum(const Lens& lens, const Eigen::Isometry3d& world_to_cam,
                                         const Mesh& mesh) {
  const Eigen::Vector3d c = world_to_cam * mesh.centre;
  const double r = mesh.radius;
  if (c.x() + r < lens.near || c.x() - r > lens.far) return false;
  // Side planes |y| = x tan_h, |z| = x tan_v: outside when the centre is farther than r beyond one.
  const double nh = std::sqrt(1.0 + lens.tan_h * lens.tan_h);
  const double nv = std::sqrt(1.0 + lens.tan_v * lens.tan_v);
  if (std::fabs(c.y()) - c.x() * lens.tan_h > r * nh) return false;
  if (std::fabs(c.z()) - c.x() * lens.tan_v > r * nv) return false;
  // A range lens: wholly beyond max_distance, every fragment is dropped.
  if (lens.range && c.norm() - r > lens.max_distance) return false;
  return true;
}

void RenderedObservationModel::setUpView(const Lens& lens, const Eigen::Isometry3d& world_to_cam) {
  // Camera frame (x forward, y left, z up) to GL eye coordinates (x right, y up, looking down -z).
  Eigen::Matrix4d cam_to_eye = Eigen::Matrix4d::Zero();
  cam_to_eye(0, 1) = -1.0;
  cam_to_eye(1, 2) = 1.0;
  cam_to_eye(2, 0) = -1.0;
  cam_to_eye(3, 3) = 1.0;
  const Eigen::Matrix4d view = cam_to_eye * world_to_cam.matrix();

  glViewport(0, 0, lens.width, lens.height);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glFrustum(-lens.near * lens.tan_h, lens.near * lens.tan_h, -lens.near * lens.tan_v,
            lens.near * lens.tan_v, lens.near, lens.far);
  glMatrixMode(GL_MODELVIEW);
  glLoadMatrixd(view.data());
  glDisable(GL_LIGHTING);
  glDisable(GL_DITHER);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  glDisable(GL_COLOR_LOGIC_OP);
  glShadeModel(GL_FLAT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glClearColor(0.0F, 0.0F, 0.0F, 0.0F);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
}

void RenderedObservationModel::drawMesh(int m) const {
  const Mesh& mesh = meshes_[m];
  glVertexPointer(3, GL_FLOAT, 0, mesh.vertices.data());
  glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(mesh.vertices.size() / 3));
}

void RenderedObservationModel::drawOccluders(const Lens& lens,
                                             const Eigen::Isometry3d& world_to_cam,
                                             const std::vector<std::pair<int, int>>& solid_states) {
  setColour(kStaticColour | 0xFF000000u);
  for (int m : static_meshes_) {
    if (inFrustum(lens, world_to_cam, meshes_[m])) drawMesh(m);
  }
  for (int m : body_meshes_) {
    if (inFrustum(lens, world_to_cam, meshes_[m])) drawMesh(m);
  }
  for (const auto& [o, s] : solid_states) {
    setColour(static_cast<std::uint32_t>(o + 1) | 0xFF000000u);
    for (int m : objects_[o].state_meshes[s]) drawMesh(m);
  }
  glFinish();
}

void RenderedObservationModel::countSolidPixels(const Lens& lens, bool any_solids, Counts& counts,
                                                IdImage* image) const {
  const int w = lens.width;
  const int h = lens.height;
  const int n_pixels = w * h;
  if (image) {
    image->width = w;
    image->height = h;
    image->ids.assign(n_pixels, IdImage::kBackground);
  }
  for (int i = 0; i < n_pixels && (image || any_solids); ++i) {
    const std::uint32_t v = pixelAt(context_->buffer, i) & 0xFFFFFFu;
    if (v == 0) continue;
    int id = IdImage::kStatic;
    if (v != kStaticColour) {
      id = static_cast<int>(v) - 1;
      ++counts.solid[id];
    }
    if (image) image->ids[(h - 1 - i / w) * w + i % w] = id;
  }
}

void RenderedObservationModel::drawAndCountProbes(const Lens& lens,
                                                  const std::vector<int>& probe_objects,
                                                  Counts& counts, IdImage* image) {
  const int w = lens.width;
  const int h = lens.height;
  const int n_pixels = w * h;
  glDepthMask(GL_FALSE);
  glDepthFunc(GL_LEQUAL);
  glEnable(GL_COLOR_LOGIC_OP);
  glLogicOp(GL_OR);
  const int n_probes = static_cast<int>(probe_objects.size());
  for (int first = 0; first < n_probes; first += kProbeBitsPerPass) {
    const int last = std::min(n_probes, first + kProbeBitsPerPass);
    glClear(GL_COLOR_BUFFER_BIT);
    for (int k = first; k < last; ++k) {
      setColour(std::uint32_t{1} << (k - first));
      drawMesh(objects_[probe_objects[k]].probe_mesh);
    }
    glFinish();
    for (int i = 0; i < n_pixels; ++i) {
      std::uint32_t bits = pixelAt(context_->buffer, i);
      while (bits) {
        const int k = first + __builtin_ctz(bits);
        bits &= bits - 1;
        const int o = probe_objects[k];
        ++counts.probe[o];
        if (image) {
          int& id = image->ids[(h - 1 - i / w) * w + i % w];
          if (id < 0) id = o;
        }
      }
    }
  }
  glDisable(GL_COLOR_LOGIC_OP);
}

void RenderedObservationModel::renderImage(const Lens& lens, const Eigen::Isometry3d& world_to_cam,
                                           const std::vector<std::pair<int, int>>& solid_states,
                                           const std::vector<int>& probe_objects, Counts& counts,
                                           IdImage* image) {
  const auto start = std::chrono::steady_clock::now();
  const int n_o = static_cast<int>(objects_.size());
  counts.solid.assign(n_o, 0);
  counts.probe.assign(n_o, 0);
  makeCurrent(lens.width, lens.height);
  setUpView(lens, world_to_cam);
  if (lens.range) useRangeProgram(lens, /*probes=*/false);
  glEnableClientState(GL_VERTEX_ARRAY);
  // Pass 1: every occluder, depth written; objects in their id (object index + 1).
  drawOccluders(lens, world_to_cam, solid_states);
  countSolidPixels(lens, !solid_states.empty(), counts, image);
  // Pass 2: probe volumes behind the occluders' depth, one colour bit each (logical OR), so
  // probes hide neither occluders nor each other.
  if (!probe_objects.empty()) {
    if (lens.range) useRangeProgram(lens, /*probes=*/true);
    drawAndCountProbes(lens, probe_objects, counts, image);
  }
  glDisableClientState(GL_VERTEX_ARRAY);
  if (lens.range) glUseProgram(0);
  stats_.render_seconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

RenderedObservationModel::View RenderedObservationModel::cull(
    const Lens& lens, const Eigen::Isometry3d& world_to_cam) const {
  const int n_o = static_cast<int>(objects_.size());
  View view;
  view.state_in_view.resize(n_o);
  view.relevant.assign(n_o, 0);
  for (int o = 0; o < n_o; ++o) {
    const ObjectInfo& info = objects_[o];
    if (inFrustum(lens, world_to_cam, meshes_[info.probe_mesh])) {
      view.probe_objects.push_back(o);
      view.relevant[o] = 1;
    }
    bool any = false;
    view.state_in_view[o].assign(info.state_meshes.size(), 0);
    for (std::size_t s = 0; s < info.state_meshes.size(); ++s) {
      for (int m : info.state_meshes[s]) {
        if (inFrustum(lens, world_to_cam, meshes_[m])) view.state_in_view[o][s] = 1;
      }
      any |= view.state_in_view[o][s] != 0;
    }
    if (any) {
      view.occluders.push_back(o);
      view.relevant[o] = 1;
    }
  }
  return view;
}

std::vector<HypothesisSet> RenderedObservationModel::visibility(double x, double y, double yaw) {
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(sensors_.size());
  for (const SensorInfo& sensor : sensors_) poses.push_back(sensorPose(x, y, yaw, sensor.mount));
  return visibilityFromSensors(poses, {});
}

std::vector<HypothesisSet> RenderedObservationModel::visibilityFrom(
    const Eigen::Isometry3d& camera, const std::vector<Solid>& body) {
  PTO_DEMAND(sensors_.size() == 1);  // the validator allows one sensor on an arm
  return visibilityFromSensors({camera}, {body});
}

void RenderedObservationModel::renderLens(const Lens& lens, const Eigen::Isometry3d& world_to_cam,
                                          const View& view, std::vector<int>& totals) {
  const int n_h = hypotheses_.size();
  const int n_o = static_cast<int>(objects_.size());
  // Group hypotheses by the occluders' states (a state with nothing in view counts as -1).
  std::map<std::vector<int>, std::vector<int>> groups;
  std::vector<int> key(view.occluders.size());
  for (int h = 0; h < n_h; ++h) {
    for (std::size_t k = 0; k < view.occluders.size(); ++k) {
      const int o = view.occluders[k];
      const int s = hypotheses_.stateOf(h, o);
      key[k] = view.state_in_view[o][s] ? s : -1;
    }
    groups[key].push_back(h);
  }
  Counts counts;
  std::vector<std::pair<int, int>> solid_states;
  std::vector<int> probes;
  for (const auto& [combo, members] : groups) {
    solid_states.clear();
    for (std::size_t k = 0; k < view.occluders.size(); ++k) {
      if (combo[k] >= 0) solid_states.emplace_back(view.occluders[k], combo[k]);
    }
    // Only the probes of objects without geometry in some of the group's hypotheses matter.
    probes.clear();
    for (int o : view.probe_objects) {
      const bool needed = std::any_of(members.begin(), members.end(), [&](int h) {
        return objects_[o].state_meshes[hypotheses_.stateOf(h, o)].empty();
      });
      if (needed) probes.push_back(o);
    }
    renderImage(lens, world_to_cam, solid_states, probes, counts, nullptr);
    ++stats_.renders;
    for (int h : members) {
      for (int o = 0; o < n_o; ++o) {
        if (!view.relevant[o]) continue;
        const bool has_geometry = !objects_[o].state_meshes[hypotheses_.stateOf(h, o)].empty();
        totals[static_cast<std::size_t>(o) * n_h + h] +=
            has_geometry ? counts.solid[o] : counts.probe[o];
      }
    }
  }
}

std::vector<HypothesisSet> RenderedObservationModel::visibilityFromSensors(
    const std::vector<Eigen::Isometry3d>& sensor_poses,
    const std::vector<std::vector<Solid>>& bodies) {
  PTO_DEMAND(sensor_poses.size() == sensors_.size());
  PTO_DEMAND(bodies.empty() || bodies.size() == sensors_.size());
  ++stats_.queries;
  const int n_h = hypotheses_.size();
  const int n_o = static_cast<int>(objects_.size());
  std::vector<HypothesisSet> seen(n_o, HypothesisSet(n_h));
  const std::size_t saved_meshes = meshes_.size();
  bool rendered = false;
  std::vector<int> totals;
  for (std::size_t s = 0; s < sensors_.size(); ++s) {
    const SensorInfo& sensor = sensors_[s];
    // The robot's own body occludes like the static world, for this sensor's images only.
    meshes_.resize(saved_meshes);
    body_meshes_.clear();
    if (!bodies.empty()) {
      for (const auto& solid : bodies[s]) {
        body_meshes_.push_back(addMesh(solid.shape, solid.pose.isometry()));
      }
    }
    totals.assign(static_cast<std::size_t>(n_o) * n_h, 0);
    bool any = false;
    for (int l = sensor.first_lens; l < sensor.first_lens + sensor.lens_count; ++l) {
      const Lens& lens = lenses_[l];
      const Eigen::Isometry3d world_to_cam = (sensor_poses[s] * lens.rotation).inverse();
      const View view = cull(lens, world_to_cam);
      if (view.probe_objects.empty() && view.occluders.empty()) continue;
      renderLens(lens, world_to_cam, view, totals);
      any = true;
    }
    if (!any) continue;
    rendered = true;
    for (int o = 0; o < n_o; ++o) {
      for (int h = 0; h < n_h; ++h) {
        if (totals[static_cast<std::size_t>(o) * n_h + h] >= sensor.min_pixels) seen[o].set(h);
      }
    }
  }
  if (!rendered) ++stats_.culled;
  body_meshes_.clear();
  meshes_.resize(saved_meshes);
  return seen;
}

std::vector<OutcomeClass> RenderedObservationModel::observe(double x, double y, double yaw) {
  return partitionByOutcome(hypotheses_, visibility(x, y, yaw));
}

std::vector<OutcomeClass> RenderedObservationModel::observeFromSensors(
    const std::vector<Eigen::Isometry3d>& sensor_poses,
    const std::vector<std::vector<Solid>>& bodies) {
  return partitionByOutcome(hypotheses_, visibilityFromSensors(sensor_poses, bodies));
}

IdImage RenderedObservationModel::render(double x, double y, double yaw, int h, int lens) {
  const Lens& l = lenses_[lens];
  const Eigen::Isometry3d world_to_cam =
      (sensorPose(x, y, yaw, sensors_[l.sensor].mount) * l.rotation).inverse();
  std::vector<std::pair<int, int>> solid_states;
  std::vector<int> probe_objects;
  for (int o = 0; o < static_cast<int>(objects_.size()); ++o) {
    const int s = hypotheses_.stateOf(h, o);
    if (objects_[o].state_meshes[s].empty()) {
      probe_objects.push_back(o);
    } else {
      solid_states.emplace_back(o, s);
    }
  }
  const Stats saved = stats_;
  Counts counts;
  IdImage image;
  renderImage(l, world_to_cam, solid_states, probe_objects, counts, &image);
  stats_ = saved;
  image.pixels = counts.solid;
  for (int o : probe_objects) image.pixels[o] = counts.probe[o];
  return image;
}

}  // namespace pto::core
