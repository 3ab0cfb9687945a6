// pybind11 bindings of the host API (testbench/vli/vli.h; docs/host-api.md, "Python"). Every
// refusal raises vpsim.Error carrying the status name, vpsim's refusal code and the message.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cstring>

#include "testbench/scene/scene_file.h"
#include "testbench/vli/vli.h"

namespace py = pybind11;
using vpsim::BlendMode;
using vpsim::BorderMode;
using vpsim::ClassifyOrder;
using vpsim::ClassTable;
using vpsim::combine_op_name;
using vpsim::CombineOp;
using vpsim::DepthCombine;
using vpsim::DepthOutput;
using vpsim::DepthWrite;
using vpsim::dmat4;
using vpsim::dvec3;
using vpsim::FaceFilter;
using vpsim::Field;
using vpsim::FieldFormat;
using vpsim::FilterRange;
using vpsim::GradientFilter;
using vpsim::LastBlend;
using vpsim::SampleFilters;
using vpsim::vli::Camera;
using vpsim::vli::Context;
using vpsim::vli::Crop;
using vpsim::vli::DepthTest;
using vpsim::vli::DirectionalLight;
using vpsim::vli::LookupTable;
using vpsim::vli::RenderBuffers;
using vpsim::vli::RenderOptions;
using vpsim::vli::RenderOutput;
using vpsim::vli::Result;
using vpsim::vli::Status;
using vpsim::vli::Volume;

namespace {

PyObject* error_type = nullptr;  // vpsim.Error (set in __init__.py: a class with attributes)

void check(const Result& r) {
  if (r.ok()) return;
  py::object e = py::reinterpret_borrow<py::object>(error_type)(vpsim::vli::status_name(r.status),
                                                                r.code, r.message);
  PyErr_SetObject(error_type, e.ptr());
  throw py::error_already_set();
}

[[noreturn]] void refuse(const std::string& code, const std::string& message) {
  check({vpsim::vli::status_of_code(code), code, message});
  throw std::logic_error("unreachable");
}

// numpy (4, 4), m[row, column] <-> GLM (column-major, m[column][row]).
dmat4 to_mat(const py::array_t<double, py::array::c_style | py::array::forcecast>& a,
             const char* what) {
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    refuse("BadValue", std::string(what) + " must be a 4x4 array");
  dmat4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[c][r] = a.at(r, c);
  return m;
}

py::array_t<double> from_mat(const dmat4& m) {
  py::array_t<double> a({4, 4});
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.mutable_at(r, c) = m[c][r];
  return a;
}

dvec3 to_vec3(const std::array<double, 3>& v) {
  return {v[0], v[1], v[2]};
}

BlendMode blend_mode(const std::string& s) {
  for (BlendMode m :
       {BlendMode::FrontToBack, BlendMode::BackToFront, BlendMode::Mip, BlendMode::MinIp,
        BlendMode::SumAndCount, BlendMode::None, BlendMode::Replace})
    if (vpsim::to_string(m) == s) return m;
  refuse("BadValue", "blend mode '" + s +
                         "' (front_to_back, back_to_front, mip, minip, sum_and_count, none, "
                         "replace)");
}

CombineOp combine_op(const std::string& s) {
  for (int i = 0; i <= static_cast<int>(CombineOp::MulLast); ++i)
    if (combine_op_name(static_cast<CombineOp>(i)) == s) return static_cast<CombineOp>(i);
  refuse("BadValue", "combining opcode '" + s + "' (docs/scene.md lists the 64)");
}

template <typename T>
T choose(const std::string& s, std::initializer_list<std::pair<const char*, T>> names,
         const char* what) {
  std::string list;
  for (const auto& [n, v] : names) {
    if (s == n) return v;
    list += (list.empty() ? "" : ", ") + std::string(n);
  }
  refuse("BadValue", std::string(what) + " '" + s + "' (" + list + ")");
}

Volume volume_from_words(const py::array& a, std::array<double, 3> spacing, int value_bits) {
  if (a.ndim() != 3) refuse("BadValue", "a volume array has 3 axes (z, y, x)");
  const bool u8 = py::isinstance<py::array_t<uint8_t>>(a);
  const bool u16 = py::isinstance<py::array_t<uint16_t>>(a);
  if (!u8 && !u16) refuse("UnsupportedType", "volume words are uint8 or uint16");
  std::array<int, 3> dims{};
  for (int i = 0; i < 3; ++i) {
    if (a.shape(2 - i) < 1 || a.shape(2 - i) > 65536)
      refuse("ImpossibleSize",
             "array axis of " + std::to_string(a.shape(2 - i)) + " voxels (1..65536 per axis)");
    dims[i] = static_cast<int>(a.shape(2 - i));
  }
  std::vector<uint16_t> words(static_cast<std::size_t>(a.size()));
  if (u8) {
    auto c = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(a);
    const uint8_t* p = c.data();
    for (std::size_t i = 0; i < words.size(); ++i) words[i] = p[i];
  } else {
    auto c = py::array_t<uint16_t, py::array::c_style | py::array::forcecast>::ensure(a);
    std::memcpy(words.data(), c.data(), words.size() * sizeof(uint16_t));
  }
  Volume v;
  check(Volume::from_words(dims, u8 ? 8 : 16, std::move(words), to_vec3(spacing), value_bits, v));
  return v;
}

py::dict render_py(const Volume& v, const Context& c, const std::string& tier,
                   const std::vector<std::string>& datapath, const std::string& hw_config,
                   const std::vector<std::string>& hw, const py::object& colour0,
                   const py::object& depth0, const py::object& colour1, const py::object& depth1) {
  RenderOptions o;
  check(vpsim::vli::parse_tier(tier, o.tier));
  o.datapath = datapath;
  o.hw_config = hw_config;
  o.hw_overrides = hw;
  RenderBuffers in;
  // Input buffers: colour (H, W, 4) and depth (H, W) arrays of any float dtype (as float32,
  // row 0 = the image's bottom, as the output); render checks their sizes and values.
  for (auto [obj, buf] : {std::pair{&colour0, &in.colour0_in},
                          {&depth0, &in.depth0_in},
                          {&colour1, &in.colour1_in},
                          {&depth1, &in.depth1_in}})
    if (!obj->is_none()) {
      auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(*obj);
      if (!a) refuse("BadValue", "an input buffer must be a numeric array");
      buf->assign(a.data(), a.data() + a.size());
    }
  RenderOutput out;
  Result r;
  {
    py::gil_scoped_release release;
    r = vpsim::vli::render(v, c, o, out, in);
  }
  check(r);
  py::array_t<float> image({out.height, out.width, 4});
  std::memcpy(image.mutable_data(), out.rgba.data(), out.rgba.size() * sizeof(float));
  py::array_t<float> depth({out.height, out.width});
  std::memcpy(depth.mutable_data(), out.depth.data(), out.depth.size() * sizeof(float));
  py::dict d;
  d["image"] = image;
  d["depth"] = depth;
  d["stats"] = out.stats;
  d["digest"] = out.digest;
  // Written depth buffers (None when the buffer has no update filter): depth (H, W) in [0, 1],
  // and for the bit-true tiers the 24-bit codes (H, W) uint32.
  for (int k = 0; k < 2; ++k) {
    const std::string key = "depth" + std::to_string(k) + "_written";
    if (out.depth_written[k].empty()) {
      d[key.c_str()] = py::none();
      d[(key + "_codes").c_str()] = py::none();
      continue;
    }
    py::array_t<float> w({out.height, out.width});
    std::memcpy(w.mutable_data(), out.depth_written[k].data(),
                out.depth_written[k].size() * sizeof(float));
    d[key.c_str()] = w;
    if (out.depth_written_codes[k].empty()) {
      d[(key + "_codes").c_str()] = py::none();
    } else {
      py::array_t<uint32_t> codes({out.height, out.width});
      std::memcpy(codes.mutable_data(), out.depth_written_codes[k].data(),
                  out.depth_written_codes[k].size() * sizeof(uint32_t));
      d[(key + "_codes").c_str()] = codes;
    }
  }
  return d;
}

}  // namespace

PYBIND11_MODULE(_vpsim, m) {
  m.doc() = "vpsim host API in the shape of VLI (docs/host-api.md)";
  m.def("_set_error_type", [](py::object t) { error_type = t.release().ptr(); });
  m.def("status_names", [] {
    std::vector<std::string> n;
    for (int s = 0; s <= static_cast<int>(Status::Internal); ++s)
      n.push_back(vpsim::vli::status_name(static_cast<Status>(s)));
    return n;
  });

  py::class_<Volume>(m, "Volume")
      .def_static(
          "load",
          [](const std::filesystem::path& f, int float_bits) {
            Volume v;
            check(Volume::load(f, v, float_bits));
            return v;
          },
          py::arg("path"), py::arg("float_bits") = 16)
      .def_static(
          "phantom",
          [](const std::string& kind, std::array<int, 3> size, int bits) {
            Volume v;
            check(Volume::phantom(kind, size, bits, v));
            return v;
          },
          py::arg("kind"), py::arg("size"), py::arg("bits") = 8)
      .def_static("_from_words", &volume_from_words, py::arg("array"), py::arg("spacing"),
                  py::arg("value_bits") = 0)
      .def_property_readonly("dims", [](const Volume& v) { return v.data().dims; })
      .def_property_readonly("word_bits", [](const Volume& v) { return v.data().word_bits; })
      .def_property_readonly("value_bits", [](const Volume& v) { return v.data().value_bits; })
      .def_property_readonly("spacing",
                             [](const Volume& v) {
                               const dvec3 s = v.data().spacing;
                               return std::array<double, 3>{s.x, s.y, s.z};
                             })
      .def_property_readonly("mapping",
                             [](const Volume& v) { return v.data().mapping.description; })
      .def("words",
           [](const Volume& v) {
             const auto& d = v.data().dims;
             py::array_t<uint16_t> a({d[2], d[1], d[0]});
             std::memcpy(a.mutable_data(), v.data().words.data(),
                         v.data().words.size() * sizeof(uint16_t));
             return a;
           })
      .def(
          "set_fields",
          [](Volume& v, const std::vector<std::tuple<int, int, std::string>>& fields) {
            std::vector<Field> out;
            for (const auto& [pos, bits, fmt] : fields)
              out.push_back(
                  {pos, bits,
                   choose<FieldFormat>(fmt,
                                       {{"unsigned_fraction", FieldFormat::UnsignedFraction},
                                        {"unsigned_integer", FieldFormat::UnsignedInteger}},
                                       "field format")});
            check(v.set_fields(out));
          },
          py::arg("fields"))
      .def("set_correction",
           [](Volume& v, const py::array_t<double, py::array::c_style | py::array::forcecast>& a) {
             check(v.set_correction(to_mat(a, "correction")));
           })
      .def_property_readonly("correction",
                             [](const Volume& v) { return from_mat(v.correction()); });

  py::class_<LookupTable>(m, "LookupTable")
      .def_static(
          "from_points",
          [](const std::vector<std::array<double, 5>>& points, int size) {
            LookupTable t;
            check(LookupTable::from_points(points, size, t));
            return t;
          },
          py::arg("points"), py::arg("size") = 4096)
      .def_static("from_entries",
                  [](const py::array_t<int64_t, py::array::c_style | py::array::forcecast>& a) {
                    if (a.ndim() != 2 || a.shape(1) != 4)
                      refuse("BadValue", "lookup table entries are an (N, 4) array of r, g, b, a");
                    std::vector<ClassTable::Entry> e(static_cast<std::size_t>(a.shape(0)));
                    for (std::size_t i = 0; i < e.size(); ++i) {
                      for (int c = 0; c < 4; ++c) {
                        const int64_t v = a.at(i, c);
                        if (v < 0 || v > (c == 3 ? 4095 : 255))
                          refuse("BadValue", "entry " + std::to_string(i) + ": " + "rgba"[c] +
                                                 " = " + std::to_string(v) +
                                                 " (r, g, b 0..255, a 0..4095)");
                      }
                      e[i] = {uint8_t(a.at(i, 0)), uint8_t(a.at(i, 1)), uint8_t(a.at(i, 2)),
                              uint16_t(a.at(i, 3))};
                    }
                    LookupTable t;
                    check(LookupTable::from_entries(e, t));
                    return t;
                  })
      .def("entries", [](const LookupTable& t) {
        py::array_t<int64_t> a({t.table().size(), 4});
        for (int i = 0; i < t.table().size(); ++i) {
          const auto& e = t.table().entries[i];
          a.mutable_at(i, 0) = e.r;
          a.mutable_at(i, 1) = e.g;
          a.mutable_at(i, 2) = e.b;
          a.mutable_at(i, 3) = e.a;
        }
        return a;
      });

  py::class_<Camera>(m, "Camera")
      .def(py::init<>())
      .def_static(
          "orbit",
          [](const Volume& v, int width, int height, double az, double el, double roll,
             double zoom) {
            Camera c;
            check(Camera::orbit(v, width, height, az, el, roll, zoom, c));
            return c;
          },
          py::arg("volume"), py::arg("width"), py::arg("height"), py::arg("azimuth") = 0.0,
          py::arg("elevation") = 0.0, py::arg("roll") = 0.0, py::arg("zoom") = 1.0)
      .def_readwrite("width", &Camera::width)
      .def_readwrite("height", &Camera::height)
#define VPSIM_MATRIX(name)                                                                     \
  def_property(                                                                                \
      #name, [](const Camera& c) { return from_mat(c.name); },                                 \
      [](Camera& c, const py::array_t<double, py::array::c_style | py::array::forcecast>& a) { \
        c.name = to_mat(a, #name);                                                             \
      })
      .VPSIM_MATRIX(model)
      .VPSIM_MATRIX(view)
      .VPSIM_MATRIX(projection)
      .VPSIM_MATRIX(viewport);
#undef VPSIM_MATRIX

  py::class_<Context>(m, "Context")
      .def(py::init<>())
      .def("set_name", &Context::set_name)
      .def("set_camera", [](Context& c, const Camera& cam) { check(c.set_camera(cam)); })
      .def(
          "set_lookup_table",
          [](Context& c, int index, const LookupTable& t, int field) {
            check(c.set_lookup_table(index, t, field));
          },
          py::arg("index"), py::arg("table"), py::arg("field") = 0)
      .def("clear_tables", [](Context& c) { check(c.clear_tables()); })
      .def("set_combine",
           [](Context& c, int unit, const std::array<std::string, 4>& ops) {
             check(c.set_combine(unit, {combine_op(ops[0]), combine_op(ops[1]),
                                        combine_op(ops[2]), combine_op(ops[3])}));
           })
      .def(
          "set_classify_order",
          [](Context& c, const std::string& order, bool weighted) {
            check(c.set_classify_order(
                choose<ClassifyOrder>(order,
                                      {{"interpolate_first", ClassifyOrder::InterpolateFirst},
                                       {"classify_first", ClassifyOrder::ClassifyFirst}},
                                      "classification order"),
                weighted));
          },
          py::arg("order"), py::arg("opacity_weighted") = false)
      .def("set_gradient_field", [](Context& c, int f) { check(c.set_gradient_field(f)); })
      .def("set_lights",
           [](Context& c, const std::vector<std::pair<std::array<double, 3>, double>>& lights) {
             std::vector<DirectionalLight> l;
             for (const auto& [d, i] : lights) l.push_back({to_vec3(d), i});
             check(c.set_lights(l));
           })
      .def(
          "set_material",
          [](Context& c, double emissive, double diffuse, double specular, double exponent,
             std::array<double, 3> specular_color) {
            check(c.set_material({emissive, diffuse, specular, exponent, to_vec3(specular_color)}));
          },
          py::arg("emissive") = 0.2, py::arg("diffuse") = 0.7, py::arg("specular") = 0.3,
          py::arg("exponent") = 20.0,
          py::arg("specular_color") = std::array<double, 3>{1.0, 1.0, 1.0})
      .def(
          "set_shading",
          [](Context& c, bool enabled, bool bidirectional) {
            check(c.set_shading(enabled, bidirectional));
          },
          py::arg("enabled"), py::arg("bidirectional") = true)
      .def(
          "set_gradient_modulation",
          [](Context& c, bool opacity, bool emissive, bool diffuse, bool specular,
             double full_scale, const std::vector<double>& table) {
            check(c.set_gradient_modulation(
                {opacity, emissive, diffuse, specular, full_scale, table}));
          },
          py::arg("opacity") = false, py::arg("emissive") = false, py::arg("diffuse") = false,
          py::arg("specular") = false, py::arg("full_scale") = 1.0,
          py::arg("table") = std::vector<double>{0.0, 1.0})
      .def("set_gradient_filter",
           [](Context& c, const std::string& f) {
             check(c.set_gradient_filter(choose<GradientFilter>(
                 f,
                 {{"central", GradientFilter::CentralDifference},
                  {"forward", GradientFilter::ForwardDifference}},
                 "gradient filter")));
           })
      .def(
          "set_blend",
          [](Context& c, const std::string& mode, bool weighted, const std::string& channel) {
            check(c.set_blend(blend_mode(mode), weighted,
                              choose<int>(channel, {{"r", 0}, {"g", 1}, {"b", 2}, {"a", 3}},
                                          "extremum channel")));
          },
          py::arg("mode"), py::arg("opacity_weighted") = true, py::arg("channel") = "a")
      .def("set_last_blend",
           [](Context& c, const std::string& mode) {
             check(c.set_last_blend(choose<LastBlend>(
                 mode,
                 {{"front_to_back", LastBlend::FrontToBack},
                  {"front_to_back_unweighted", LastBlend::FrontToBackUnweighted},
                  {"back_to_front", LastBlend::BackToFront},
                  {"back_to_front_unweighted", LastBlend::BackToFrontUnweighted},
                  {"replace", LastBlend::Replace},
                  {"none", LastBlend::None}},
                 "last blend")));
           })
      .def(
          "set_early_ray_termination",
          [](Context& c, bool enabled, double threshold) {
            check(c.set_early_ray_termination(enabled, threshold));
          },
          py::arg("enabled"), py::arg("threshold") = 0.95)
      .def(
          "set_opacity_correction",
          [](Context& c, bool enabled, double spacing) {
            check(c.set_opacity_correction(enabled, spacing));
          },
          py::arg("enabled"), py::arg("reference_spacing") = 0.0)
      .def("set_z_sampling", [](Context& c, double z) { check(c.set_z_sampling(z)); })
      .def(
          "set_filters",
          [](Context& c, const std::optional<std::array<double, 2>>& gradient_magnitude,
             const std::optional<std::array<double, 2>>& sample_alpha,
             const std::optional<std::array<double, 2>>& accumulated_alpha,
             const std::string& face) {
            SampleFilters f;
            if (face == "front")
              f.face = FaceFilter::Front;
            else if (face == "back")
              f.face = FaceFilter::Back;
            else if (face != "off")
              refuse("BadValue", "face filter '" + face + "' (off, front, back)");
            auto set = [](FilterRange& r, const std::optional<std::array<double, 2>>& v) {
              if (v) r = {true, (*v)[0], (*v)[1]};
            };
            set(f.gradient_magnitude, gradient_magnitude);
            set(f.sample_alpha, sample_alpha);
            set(f.accumulated_alpha, accumulated_alpha);
            check(c.set_filters(f));
          },
          py::arg("gradient_magnitude") = py::none(), py::arg("sample_alpha") = py::none(),
          py::arg("accumulated_alpha") = py::none(), py::arg("face") = "off")
      .def(
          "set_border",
          [](Context& c, const std::string& mode, uint32_t value) {
            check(c.set_border(
                {choose<BorderMode>(mode, {{"value", BorderMode::Value}, {"edge", BorderMode::Edge}},
                                    "border mode"),
                 value}));
          },
          py::arg("mode"), py::arg("value") = 0)
      .def("set_depth_output",
           [](Context& c, const std::string& o) {
             check(c.set_depth_output(choose<DepthOutput>(
                 o,
                 {{"first_nonzero", DepthOutput::FirstNonZero},
                  {"termination", DepthOutput::Termination}},
                 "depth output")));
           })
      .def(
          "set_crop",
          [](Context& c, std::array<double, 3> lo, std::array<double, 3> hi,
             const std::string& preset) {
            Crop k;
            k.preset = choose<Crop::Preset>(preset,
                                            {{"sub_volume", Crop::Preset::SubVolume},
                                             {"cross", Crop::Preset::Cross},
                                             {"fence", Crop::Preset::Fence},
                                             {"inverted_sub_volume", Crop::Preset::InvertedSubVolume},
                                             {"inverted_cross", Crop::Preset::InvertedCross},
                                             {"inverted_fence", Crop::Preset::InvertedFence}},
                                            "crop preset");
            k.lo = to_vec3(lo);
            k.hi = to_vec3(hi);
            check(c.set_crop(k));
          },
          py::arg("lo"), py::arg("hi"), py::arg("preset") = "sub_volume")
      .def("clear_crop", [](Context& c) { check(c.clear_crop()); })
      .def(
          "add_cut_plane",
          [](Context& c, std::array<double, 4> plane, double thickness, double falloff,
             bool keep_inside) { check(c.add_cut_plane({plane, thickness, falloff, keep_inside})); },
          py::arg("plane"), py::arg("thickness") = 1.0, py::arg("falloff") = 0.0,
          py::arg("keep_inside") = true)
      .def("clear_cut_planes", [](Context& c) { check(c.clear_cut_planes()); })
      .def("set_depth_tests",
           [](Context& c, const std::string& t0, const std::string& t1) {
             auto test = [](const std::string& s) {
               return choose<DepthTest>(s,
                                        {{"fail", DepthTest::Fail},
                                         {"less", DepthTest::Less},
                                         {"less_equal", DepthTest::LessEqual},
                                         {"equal", DepthTest::Equal},
                                         {"greater_equal", DepthTest::GreaterEqual},
                                         {"greater", DepthTest::Greater},
                                         {"not_equal", DepthTest::NotEqual},
                                         {"pass", DepthTest::Pass}},
                                        "depth test");
             };
             check(c.set_depth_tests(test(t0), test(t1)));
           })
      .def("set_depth_combine",
           [](Context& c, const std::string& f) {
             check(c.set_depth_combine(choose<DepthCombine>(f,
                                                            {{"all", DepthCombine::All},
                                                             {"and", DepthCombine::And},
                                                             {"or", DepthCombine::Or},
                                                             {"xor", DepthCombine::Xor}},
                                                            "depth combine function")));
           })
      .def("set_depth_update_filter",
           [](Context& c, int buffer, const std::string& w) {
             check(c.set_depth_update_filter(
                 buffer, choose<DepthWrite>(w,
                                            {{"none", DepthWrite::None},
                                             {"first_hit", DepthWrite::FirstHit},
                                             {"termination", DepthWrite::Termination}},
                                            "depth update filter")));
           })
      .def("set_depth_clear",
           [](Context& c, int buffer, int64_t code) {
             if (code < 0 || code > int64_t(vpsim::kMaxDepthCode))
               refuse("BadArgument", "depth clear code " + std::to_string(code) + " (0 .. " +
                                         std::to_string(vpsim::kMaxDepthCode) + ")");
             check(c.set_depth_clear(buffer, uint32_t(code)));
           })
      .def(
          "to_yaml",
          [](const Context& c, const Volume& v, bool with_volume) {
            std::string y;
            check(vpsim::vli::to_yaml(v, c, y, with_volume));
            return y;
          },
          py::arg("volume"), py::arg("with_volume") = false)
      .def("check", [](const Context& c, const Volume& v) { check(vpsim::vli::check_scene(v, c)); });

  m.def(
      "load_scene",
      [](const std::filesystem::path& f, const std::vector<std::string>& overrides) {
        Volume v;
        Context c;
        check(vpsim::vli::load_scene(f, v, c, overrides));
        return py::make_tuple(v, c);
      },
      py::arg("path"), py::arg("overrides") = std::vector<std::string>{});
  m.def(
      "context_from_yaml",
      [](const std::string& text, Volume& v) {
        Context c;
        check(vpsim::vli::context_from_yaml(text, v, c, "<context>"));
        return c;
      },
      py::arg("text"), py::arg("volume"));
  m.def("render", &render_py, py::arg("volume"), py::arg("context"), py::arg("tier") = "functional",
        py::arg("datapath") = std::vector<std::string>{}, py::arg("hw_config") = "",
        py::arg("hw") = std::vector<std::string>{}, py::arg("colour0") = py::none(),
        py::arg("depth0") = py::none(), py::arg("colour1") = py::none(),
        py::arg("depth1") = py::none());
}
