#include "sequencer/command_processor.h"

#include <algorithm>
#include <limits>

#include "sim/error.h"
#include "sim/host_time.h"

namespace vpsim::sequencer {

namespace {
using pipelines::Rgba;
constexpr std::int64_t kMaxSize = std::numeric_limits<std::int32_t>::max();

const RegisterInfo& info(std::uint32_t address) {
  return register_map()[register_index(address)];
}

// Reads registers of the file by address; refusals name the register.
struct Registers {
  const std::vector<std::uint64_t>& v;
  std::uint64_t operator()(std::uint32_t address) const { return v[register_index(address)]; }
  std::int64_t s(std::uint32_t address) const {
    return static_cast<std::int64_t>((*this)(address));
  }
  bool on(std::uint32_t address) const { return (*this)(address) != 0; }
  // A field value in [lo, hi], or RegisterRange naming the register.
  int in(std::uint32_t address, std::int64_t lo, std::int64_t hi, const char* what) const {
    const std::int64_t x = s(address);
    if (x < lo || x > hi)
      fail("RegisterRange", "{} (0x{:03x}) = {}: {} is {}..{}", info(address).name, address, x,
           what, lo, hi);
    return static_cast<int>(x);
  }
};

// The volume size registers VOLUME_X/Y/Z and, with them, VOXEL_BITS; `when` ends the
// refusals' message (which DMA needed them first).
std::array<int, 3> volume_dims(const Registers& r, const std::string& when) {
  const std::string what = "a volume size" + when;
  std::array<int, 3> dims{};
  for (int a = 0; a < 3; ++a)
    dims[std::size_t(a)] = r.in(VOLUME_X + 8 * std::uint32_t(a), 1, kMaxSize, what.c_str());
  return dims;
}
VolumeFormat volume_format(const Registers& r, const std::string& when) {
  VolumeFormat f;
  f.dims = volume_dims(r, when);
  f.word_bits = int(r(VOXEL_BITS));
  if (f.word_bits != 8 && f.word_bits != 16 && f.word_bits != 32)
    fail("RegisterRange", "VOXEL_BITS (0x{:03x}) = {}: 8, 16 or 32{}", std::uint32_t(VOXEL_BITS),
         f.word_bits, when);
  return f;
}

// Entries of a table's DMA buffer: every one of [0, n) written, none past n.
void check_table(const TableDma& t, std::uint32_t space, std::size_t n, const char* size_reg) {
  std::size_t have = 0, past = 0;
  for (std::size_t i = 0; i < t.written.size(); ++i)
    if (t.written[i]) (i < n ? have : past) += 1;
  if (have < n)
    fail("NoTable", "RENDER_START: {} entries of the {} (DMA space {}) written, {} needs {}", have,
         table_space_name(space), space, size_reg, n);
  if (past)
    fail("BadDmaAddress",
         "RENDER_START: {} entries of the {} (DMA space {}) written past its {} entries ({})", past,
         table_space_name(space), space, n, size_reg);
}

std::uint64_t entry_bits(const TableDma& t, std::size_t i, int bytes) {
  std::uint64_t v = 0;
  for (int k = 0; k < bytes; ++k)
    v |= std::uint64_t(t.bytes[i * std::size_t(bytes) + std::size_t(k)]) << (8 * k);
  return v;
}

// The scalar entries of table `space` (n of them), each at most `max`.
std::vector<std::int64_t> scalar_table(const TableDma& t, std::uint32_t space, std::size_t n,
                                       std::int64_t max, const char* size_reg, const char* format) {
  check_table(t, space, n, size_reg);
  const int eb = kTableEntryBytes[space - kFirstTableSpace];
  std::vector<std::int64_t> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t e = entry_bits(t, i, eb);
    if (e > std::uint64_t(max))
      fail("BadTableEntry", "{} entry {} = {}: {} is at most {}", table_space_name(space), i, e,
           format, max);
    out[i] = static_cast<std::int64_t>(e);
  }
  return out;
}
}  // namespace

ChipProgram program_from(const std::vector<std::uint64_t>& regs, const TableDma (&tables)[8]) {
  const Registers r{regs};
  ChipProgram out;
  DatapathSetup& s = out.setup;
  // Datapath widths.
  pipelines::DatapathConfig& c = s.cfg;
  c.position_frac = int(r(POSITION_FRAC));
  c.depth_frac = int(r(DEPTH_FRAC));
  c.weight_bits = int(r(WEIGHT_BITS));
  c.interp_extra_frac = int(r(INTERP_EXTRA_FRAC));
  c.color_frac = int(r(COLOR_FRAC));
  c.opacity_index_bits = int(r(OPACITY_INDEX_BITS));
  c.gcorr_frac = int(r(GCORR_FRAC));
  c.rmap_size = int(r(RMAP_SIZE));
  c.rmap_bilinear = r.on(RMAP_BILINEAR);
  c.rmap_frac = int(r(RMAP_FRAC));
  c.rmap_coord_frac = int(r(RMAP_COORD_FRAC));
  c.gm_table_size = int(r(GM_TABLE_SIZE));
  c.sum_bits = int(r(SUM_BITS));
  c.count_bits = int(r(COUNT_BITS));
  c.ert_threshold_bits = int(r(ERT_THRESHOLD_BITS));
  c.depth_bits = int(r(DEPTH_BITS));
  c.output_bits = int(r(OUTPUT_BITS));
  c.validate();
  s.pf = c.position_frac;
  s.wb = c.weight_bits;
  s.up = c.interp_extra_frac;
  s.cf = c.color_frac;

  // Geometry.
  out.volume = volume_format(r, "");
  const VolumeFormat& vf = out.volume;
  ViewSetup& v = s.view;
  // The active sub-volume: a box of the stored volume, base and size in range of VOLUME_X/Y/Z.
  for (int a = 0; a < 3; ++a) {
    const std::uint32_t o = 8 * std::uint32_t(a);
    const int base = r.in(SUBVOL_BASE_X + o, 0, vf.dims[std::size_t(a)] - 1,
                          "an active sub-volume's first voxel (0..VOLUME - 1)");
    v.volume_base[std::size_t(a)] = base;
    v.volume_dims[std::size_t(a)] = r.in(SUBVOL_X + o, 1, vf.dims[std::size_t(a)] - base,
                                         "an active sub-volume's size (1..VOLUME - SUBVOL_BASE)");
  }
  const std::uint64_t perm = r(PERMUTATION);
  bool seen[3] = {false, false, false};
  for (int a = 0; a < 3; ++a) {
    const int axis = int((perm >> (2 * a)) & 3);
    if (axis > 2 || seen[axis])
      fail("RegisterRange", "PERMUTATION (0x{:03x}) = 0x{:02x}: not a permutation of x, y, z",
           std::uint32_t(PERMUTATION), perm);
    seen[axis] = true;
    v.axis[std::size_t(a)] = axis;
    v.permuted_dims[std::size_t(a)] = v.volume_dims[std::size_t(axis)];
  }
  v.flip[2] = r.on(FLIP_Z);
  v.last_column = r.in(IMAGE_WIDTH, 1, kMaxSize, "an image size");
  v.last_row = r.in(IMAGE_HEIGHT, 1, kMaxSize, "an image size");
  v.last_slice = r.in(SLICES, 1, kMaxSize, "the sample slices");
  s.nx = v.permuted_dims[0];
  s.ny = v.permuted_dims[1];
  s.nz = v.permuted_dims[2];

  // Fields and classification.
  auto field = [&](int k) {
    const std::uint32_t o = 0x18 * std::uint32_t(k);
    pipelines::FieldExtractor f;
    f.bits = r.in(FIELD_BITS + o, 4, 16, "a field width");
    f.position = r.in(FIELD_POS + o, 0, vf.word_bits - f.bits, "the field's lowest bit");
    f.fraction = r.on(FIELD_FRACTION + o);
    return f;
  };
  s.leaves = r.in(LEAVES, 1, 4, "the classified fields");
  s.field = field(0);
  for (int l = 1; l < s.leaves; ++l) s.leaf_fields.push_back(field(l));
  s.grad_field = field(4);
  s.classify_first = r.on(CLASSIFY_FIRST);
  s.cf_weighted = r.on(CF_WEIGHTED);
  s.forward_gradient = r.on(FORWARD_GRADIENT);
  s.multi = s.leaves > 1 && !s.classify_first;
  s.cls.more.resize(std::size_t(s.leaves - 1));
  for (int u = 0; u < 3; ++u)
    for (int ch = 0; ch < 4; ++ch)
      s.cls.ops[std::size_t(u)][std::size_t(ch)] =
          static_cast<CombineOp>((r(COMBINE_OPS + 8 * std::uint32_t(u)) >> (6 * ch)) & 63);
  const int in_frac = s.classify_first ? 0 : s.up;
  for (int l = 0; l < s.leaves; ++l) {
    const std::uint32_t space = kFirstTableSpace + std::uint32_t(l);
    const TableDma& t = tables[l];
    const std::uint32_t size_reg = LUT_SIZE + 8 * std::uint32_t(l);
    const std::size_t n = std::size_t(r.in(size_reg, 1, 4096, "a classification table's entries"));
    check_table(t, space, n, info(size_reg).name);
    std::vector<Rgba>& lut = out.tables.lut[l];
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint64_t e = entry_bits(t, i, kTableEntryBytes[l]);
      const std::uint64_t alpha = e >> 24;
      if (alpha > 4095)
        fail("BadTableEntry", "{} entry {}: alpha {} is 12 bits (at most 4095)",
             table_space_name(space), i, alpha);
      lut.push_back(
          pipelines::Classifier::entry_of(std::int64_t(e & 255), std::int64_t(e >> 8 & 255),
                                          std::int64_t(e >> 16 & 255), std::int64_t(alpha), s.cf));
    }
    const bool fraction = l == 0 ? s.field.fraction : s.leaf_fields[std::size_t(l - 1)].fraction;
    (l == 0 ? s.classifier : s.leaf_classifier.emplace_back()) =
        pipelines::Classifier(lut, fraction, in_frac);
  }
  for (int l = s.leaves; l < 4; ++l)
    check_table(tables[l], kFirstTableSpace + std::uint32_t(l), 0, "LEAVES");

  // Opacity correction, gradient correction, illumination.
  const std::int64_t one = std::int64_t{1} << s.cf;
  s.correct = r.on(OPACITY_CORRECT);
  const std::size_t opacity_n = s.correct ? std::size_t{1} << c.opacity_index_bits : 0;
  out.tables.opacity =
      scalar_table(tables[4], std::uint32_t(DmaSpace::Opacity), opacity_n, one,
                   s.correct ? "OPACITY_INDEX_BITS" : "OPACITY_CORRECT = 0", "U1.color_frac");
  if (s.correct) s.opacity = pipelines::OpacityCorrector(c.opacity_index_bits, s.cf);
  s.shade = r.on(SHADE);
  std::array<std::array<std::int64_t, 3>, 3> g{};
  const std::uint32_t gc[6] = {GCORR_00, GCORR_01, GCORR_02, GCORR_11, GCORR_12, GCORR_22};
  for (int k = 0, row = 0; row < 3; ++row)
    for (int col = row; col < 3; ++col) g[std::size_t(row)][std::size_t(col)] = r.s(gc[k++]);
  s.gcorr = pipelines::GradientCorrector(g, r.on(GCORR_DIAGONAL), 0);
  const std::size_t texels = s.shade ? 6 * std::size_t(c.rmap_size) * std::size_t(c.rmap_size) : 0;
  const std::int64_t u4 = (std::int64_t{16} << c.rmap_frac) - 1;
  const char* rmap_size = s.shade ? "RMAP_SIZE (6 faces)" : "SHADE = 0";
  out.tables.rmap_diffuse = scalar_table(tables[6], std::uint32_t(DmaSpace::RmapDiffuse), texels,
                                         u4, rmap_size, "U4.rmap_frac");
  out.tables.rmap_specular = scalar_table(tables[7], std::uint32_t(DmaSpace::RmapSpecular), texels,
                                          u4, rmap_size, "U4.rmap_frac");
  if (s.shade) s.rmap = pipelines::ReflectanceMap(c);
  s.material = {r.s(MATERIAL_EMISSIVE), r.s(MATERIAL_DIFFUSE), r.s(MATERIAL_SPECULAR)};
  for (int k = 0; k < 3; ++k) s.spec_color[k] = r.s(SPECULAR_R + 8 * std::uint32_t(k));

  // Gradient magnitude and the sample filters.
  const std::uint64_t gm = r(GM_MODULATE), fe = r(FILTER_ENABLE);
  s.gm.opacity = gm & 1, s.gm.emissive = gm & 2, s.gm.diffuse = gm & 4, s.gm.specular = gm & 8;
  FilterRegisters& fr = s.filters;
  fr.gm = fe & 1, fr.alpha = fe & 2, fr.acc = fe & 4;
  fr.face = static_cast<FaceFilter>(r.in(FILTER_FACE, 0, 2, "a face filter"));
  fr.any = fe != 0 || fr.face != FaceFilter::Off;
  fr.gm_lo = r.s(FILTER_GM_LO), fr.gm_hi = r.s(FILTER_GM_HI);
  fr.alpha_lo = r.s(FILTER_ALPHA_LO), fr.alpha_hi = r.s(FILTER_ALPHA_HI);
  fr.acc_lo = r.s(FILTER_ACC_LO), fr.acc_hi = r.s(FILTER_ACC_HI);
  s.need_magnitude = s.gm.any() || fr.gm;
  const std::size_t gm_n = s.need_magnitude ? std::size_t(c.gm_table_size) : 0;
  out.tables.gm = scalar_table(tables[5], std::uint32_t(DmaSpace::Modulation), gm_n,
                               std::int64_t{1} << pipelines::GradientMagnitudeUnit::kFactorFrac,
                               s.need_magnitude ? "GM_TABLE_SIZE" : "GM_MODULATE = 0", "U1.12");
  if (s.need_magnitude)
    s.gmu = pipelines::GradientMagnitudeUnit(r.s(GM_K_MANT), int(r.s(GM_K_EXP)), c.gm_table_size);

  // Compositor.
  pipelines::CompositorConfig& k = s.comp;
  k.mode = static_cast<BlendMode>(r.in(BLEND_MODE, 0, 6, "a blend mode"));
  k.weighted = r.on(BLEND_WEIGHTED);
  k.ext = int(r(BLEND_CHANNEL));
  k.ert = r.on(ERT_ENABLE);
  k.ert_bits = c.ert_threshold_bits;
  k.ert_code = r.in(ERT_THRESHOLD, 0, (1 << c.ert_threshold_bits) - 1, "the threshold code");
  k.depth_mode = static_cast<DepthOutput>(r(DEPTH_MODE));
  k.f = s.cf;
  k.depth_frac = c.depth_frac;
  k.depth_bits = c.depth_bits;
  k.sum_max = (std::int64_t{1} << c.sum_bits) - 1;
  k.count_max = (std::int64_t{1} << c.count_bits) - 1;
  s.far_code = r.in(FAR_DEPTH, 0, (std::int64_t{1} << c.depth_bits) - 1, "a depth code");
  // Depth unit: every code of the test (3 bits) and combine (2 bits) registers is one.
  pipelines::DepthTestConfig& dk = s.depth;
  for (std::uint32_t b = 0; b < 2; ++b) {
    dk.test[b] = static_cast<DepthTest>(r(DEPTH_TEST0 + 8 * b));
    dk.write[b] =
        static_cast<DepthWrite>(r.in(DEPTH_WRITE0 + 8 * b, 0, 2, "a depth write filter (0..2)"));
  }
  dk.combine = static_cast<DepthCombine>(r(DEPTH_COMBINE));
  dk.depth_grows = r.on(DEPTH_GROWS);
  s.depth_in = (r(DEPTH_LAYERS) & 1) != 0;
  s.depth_back = (r(DEPTH_LAYERS) & 2) != 0;
  s.depth_layers = s.depth_in || s.depth_back;
  s.last_blend = static_cast<LastBlend>(r.in(LAST_BLEND_MODE, 0, 5, "a last blend mode"));
  if ((dk.testing() || dk.writing()) && c.depth_bits != 24)
    fail("BadDatapath",
         "DEPTH_BITS = {} with depth tests or writes (DEPTH_TEST0/1, DEPTH_WRITE0/1): they take "
         "24-bit codes",
         c.depth_bits);

  // DDA registers (Fig. 6).
  std::int64_t* dda[14] = {&s.ox,  &s.oy,  &s.oz,  &s.dxx, &s.dxy, &s.dxz, &s.dyx,
                           &s.dyy, &s.dyz, &s.dzz, &s.d0,  &s.dDx, &s.dDy, &s.dDz};
  for (std::uint32_t i = 0; i < 14; ++i) *dda[i] = r.s(ORIGIN_XV + 8 * i);
  s.zmax = static_cast<std::int64_t>(s.nz - 1) << s.pf;
  const std::int64_t vox = std::int64_t{1} << s.pf;
  s.xlo = s.ylo = 1 - vox;
  s.xhi = s.nx * vox - 1;
  s.yhi = s.ny * vox - 1;

  // Border: the record unit makes the border record of the border voxel word as it makes any
  // voxel's (value, leaf values or classify-first RGBA; zero gradients).
  s.border_edge = r.on(BORDER_MODE);
  const std::uint32_t bw = s.border_word = static_cast<std::uint32_t>(r(BORDER_VALUE));
  auto leaf_value = [&](int l) {
    return l == 0 ? s.field(bw) : s.leaf_fields[std::size_t(l - 1)](bw);
  };
  if (s.classify_first) {
    Rgba leaf[4] = {};
    for (int l = 0; l < s.leaves; ++l) {
      const pipelines::Classifier& cl =
          l == 0 ? s.classifier : s.leaf_classifier[std::size_t(l - 1)];
      leaf[l] = out.tables.lut[l][std::size_t(cl.index(leaf_value(l)))];
    }
    Rgba col = pipelines::combine_tree(s.cls, leaf, s.leaves, s.cf);
    for (int ch = 0; ch < 4; ++ch)
      s.border_record[ch] = static_cast<std::int32_t>(
          s.cf_weighted && ch < 3 ? pipelines::weight_color(col[3], col[ch], s.cf) : col[ch]);
  } else {
    for (int l = 0; l < (s.multi ? s.leaves : 1); ++l)
      s.border_record[l] = static_cast<std::int32_t>(leaf_value(l)) << s.up;
  }
  s.crop = r.on(CROP_ENABLE);
  for (std::uint32_t a = 0; a < 3; ++a) {
    s.crop_lo[a] = r.s(CROP_LO_X + 8 * a);
    s.crop_hi[a] = r.s(CROP_HI_X + 8 * a);
  }
  s.crop_function = static_cast<std::uint8_t>(r(CROP_FUNCTION));
  s.cut_planes = r.in(CUT_PLANES, 0, kMaxCutPlanes, "the cut planes in use");
  for (std::uint32_t k = 0; k < std::uint32_t(kMaxCutPlanes); ++k) {
    pipelines::CutPlaneRegisters& c = s.cut[k];
    const std::uint32_t b = k * kCutStride;
    for (std::uint32_t a = 0; a < 3; ++a) c.n[a] = r.s(CUT0_NX + b + 8 * a);
    c.d = r.s(CUT0_D + b);
    c.t = r.s(CUT0_T + b);
    c.r = r.s(CUT0_R + b);
    c.keep_inside = r.on(CUT0_KEEP + b);
  }
  return out;
}

CommandProcessor::CommandProcessor(const ChipConfig& cfg)
    : cfg_(cfg), regs_(register_map().size(), 0) {
  regs_[0] = kChipId;
  const int lut = std::max(cfg.lut_large_entries, cfg.lut_small_entries);
  const int capacity[8] = {
      lut, lut, lut, lut, cfg.opacity_entries, cfg.gm_entries, cfg.rmap_entries, cfg.rmap_entries};
  for (int t = 0; t < 8; ++t) {
    tables_[t].bytes.assign(std::size_t(capacity[t]) * std::size_t(kTableEntryBytes[t]), 0);
    tables_[t].written.assign(std::size_t(capacity[t]), false);
  }
}

CommandProcessor::~CommandProcessor() = default;

Chip& CommandProcessor::chip() {
  if (!chip_) fail("NotStarted", "the chip has not run a frame (no RENDER_START)");
  return *chip_;
}

void CommandProcessor::write_register(std::uint32_t address, std::uint64_t value) {
  const std::size_t i = register_index(address);
  if (i == register_map().size())
    fail("BadRegister", "WRITE_REG to address 0x{:03x}: no register there (docs/command-stream.md)",
         address);
  const RegisterInfo& r = register_map()[i];
  if (!r.host)
    fail("BadRegister", "WRITE_REG to {} (0x{:03x}): the register is read-only", r.name, address);
  if (chip_)
    fail("BadSequence", "WRITE_REG to {} after RENDER_START: one frame per stream", r.name);
  if (r.width < 64 && !r.is_signed && (value >> r.width) != 0)
    fail("RegisterRange", "WRITE_REG {} (0x{:03x}) = 0x{:x}: the register has {} bits", r.name,
         address, value, r.width);
  if (r.width < 64 && r.is_signed) {
    const std::int64_t x = static_cast<std::int64_t>(value),
                       half = std::int64_t{1} << (r.width - 1);
    if (x < -half || x >= half)
      fail("RegisterRange",
           "WRITE_REG {} (0x{:03x}) = {}: the register has {} bits, signed ({}..{})", r.name,
           address, x, r.width, -half, half - 1);
  }
  if (volume_started_ && (address == VOXEL_BITS || (address >= VOLUME_X && address <= VOLUME_Z)))
    fail("BadSequence", "WRITE_REG to {} after the volume's DMA began: it fixes the volume format",
         r.name);
  regs_[i] = value;
}

void CommandProcessor::dma_write(link::PayloadReader& p) {
  const std::uint32_t space = p.u32("DMA space");
  const std::uint64_t addr = p.u64("DMA address");
  const std::size_t n = p.left();
  const std::uint8_t* data = p.bytes(n, "DMA data");
  if (chip_) fail("BadSequence", "DMA_WRITE to space {} after RENDER_START", space);
  if (space >= kFirstTableSpace && space <= kLastTableSpace)
    return table_write(space, addr, data, n);
  if (space == static_cast<std::uint32_t>(DmaSpace::LeapBitmap)) return leap_write(addr, data, n);
  if (space >= kFirstDepthSpace && space <= kLastDepthSpace)
    return depth_write(space, addr, data, n);
  if (space != static_cast<std::uint32_t>(DmaSpace::Volume))
    fail("BadDmaSpace",
         "DMA_WRITE to space {}: the volume (space {}), the tables (spaces {}..{}), the "
         "space-leaping bitmap (space {}) and the depth buffers and colour layers (spaces "
         "{}..{}) are written by DMA",
         space, static_cast<std::uint32_t>(DmaSpace::Volume), kFirstTableSpace, kLastTableSpace,
         static_cast<std::uint32_t>(DmaSpace::LeapBitmap), kFirstDepthSpace, kLastDepthSpace);
  if (!volume_started_) {
    // The first volume DMA fixes the volume format: the DMA buffer's fetch units.
    const VolumeFormat f = volume_format(Registers{regs_}, " (written before the volume's DMA)");
    grid_ = make_fetch_grid(f.dims, f.word_bits,
                            static_cast<int>(cfg_.memory.geometry().burst_bytes()));
    const std::uint64_t units = std::uint64_t(grid_.units[0]) * std::uint64_t(grid_.units[1]) *
                                std::uint64_t(grid_.units[2]);
    volume_.assign(units * std::uint64_t(grid_.unit_bytes), 0);
    unit_written_.assign(units, false);
    volume_started_ = true;
  }
  const std::uint64_t ub = std::uint64_t(grid_.unit_bytes);
  if (addr % ub || n % ub)
    fail("BadDmaAddress",
         "DMA_WRITE of {} bytes at volume offset {}: whole fetch units of {} bytes", n, addr, ub);
  if (addr > volume_.size() || n > volume_.size() - addr)
    fail(
        "BadDmaAddress",
        "DMA_WRITE of {} bytes at volume offset {}: the volume's {}x{}x{} fetch units are {} bytes",
        n, addr, grid_.units[0], grid_.units[1], grid_.units[2], volume_.size());
  std::copy_n(data, n, volume_.begin() + static_cast<std::ptrdiff_t>(addr));
  for (std::uint64_t u = addr / ub; u < (addr + n) / ub; ++u)
    if (!unit_written_[u]) {
      unit_written_[u] = true;
      ++units_written_;
    }
  if (units_written_ == unit_written_.size()) status_ |= kStatusVolume;
  dma_written_ += n;
}

void CommandProcessor::table_write(std::uint32_t space, std::uint64_t addr,
                                   const std::uint8_t* data, std::size_t n) {
  TableDma& t = tables_[space - kFirstTableSpace];
  const std::uint64_t eb = std::uint64_t(kTableEntryBytes[space - kFirstTableSpace]);
  if (addr % eb || n % eb || n == 0)
    fail("BadDmaAddress", "DMA_WRITE of {} bytes at offset {} of the {}: whole entries of {} bytes",
         n, addr, table_space_name(space), eb);
  if (addr > t.bytes.size() || n > t.bytes.size() - addr)
    fail("BadDmaAddress",
         "DMA_WRITE of {} bytes at offset {} of the {}: its SRAM holds {} entries ({} bytes; "
         "tables.* of the hardware configuration)",
         n, addr, table_space_name(space), t.written.size(), t.bytes.size());
  std::copy_n(data, n, t.bytes.begin() + static_cast<std::ptrdiff_t>(addr));
  for (std::uint64_t e = addr / eb; e < (addr + n) / eb; ++e) t.written[e] = true;
  table_written_ += n;
}

void CommandProcessor::leap_write(std::uint64_t addr, const std::uint8_t* data, std::size_t n) {
  const int block = cfg_.space_leaping_block;
  if (block <= 0)
    fail("BadDmaSpace",
         "DMA_WRITE to the space-leaping bitmap (space {}): this chip has no space-leaping unit "
         "(space_leaping.block is off)",
         static_cast<std::uint32_t>(DmaSpace::LeapBitmap));
  if (leap_.bytes.empty()) {
    int nb[3];
    // Blocks of the active sub-volume (SUBVOL_X/Y/Z, range-checked at RENDER_START).
    const Registers r{regs_};
    const std::array<int, 3> stored = volume_dims(r, " (written before the bitmap's DMA)");
    std::array<int, 3> box{};
    for (int a = 0; a < 3; ++a)
      box[std::size_t(a)] = r.in(SUBVOL_X + 8 * std::uint32_t(a), 1, stored[std::size_t(a)],
                                 "an active sub-volume's size (written before the bitmap's DMA)");
    leap_blocks(box, block, nb);
    leap_.bytes.assign(std::size_t(nb[0]) * std::size_t(nb[1]) * std::size_t(nb[2]), 0);
    leap_.written.assign(leap_.bytes.size(), false);
  }
  if (addr > leap_.bytes.size() || n > leap_.bytes.size() - addr || n == 0)
    fail("BadDmaAddress",
         "DMA_WRITE of {} bytes at offset {} of the space-leaping bitmap: it holds {} blocks (one "
         "byte each)",
         n, addr, leap_.bytes.size());
  std::copy_n(data, n, leap_.bytes.begin() + static_cast<std::ptrdiff_t>(addr));
  std::fill_n(leap_.written.begin() + static_cast<std::ptrdiff_t>(addr), n, true);
  table_written_ += n;
}

void CommandProcessor::depth_write(std::uint32_t space, std::uint64_t addr,
                                   const std::uint8_t* data, std::size_t n) {
  const int b = int(space - kFirstDepthSpace);
  TableDma& t = depth_dma_[b];
  const std::uint64_t eb = std::uint64_t(kDepthInputPixelBytes[b]);
  if (t.bytes.empty()) {  // one entry per pixel of the image (IMAGE_WIDTH x IMAGE_HEIGHT)
    const Registers r{regs_};
    const std::uint64_t px =
        std::uint64_t(r.in(IMAGE_WIDTH, 1, kMaxSize, "an image size (written before the DMA)")) *
        std::uint64_t(r.in(IMAGE_HEIGHT, 1, kMaxSize, "an image size (written before the DMA)"));
    t.bytes.assign(px * eb, 0);
    t.written.assign(px, false);
  }
  if (addr % eb || n % eb || n == 0)
    fail("BadDmaAddress",
         "DMA_WRITE of {} bytes at offset {} of DMA space {}: whole entries of {} bytes", n, addr,
         space, eb);
  if (addr > t.bytes.size() || n > t.bytes.size() - addr)
    fail("BadDmaAddress",
         "DMA_WRITE of {} bytes at offset {} of DMA space {}: it holds one entry per pixel, {} "
         "entries ({} bytes)",
         n, addr, space, t.written.size(), t.bytes.size());
  std::copy_n(data, n, t.bytes.begin() + static_cast<std::ptrdiff_t>(addr));
  for (std::uint64_t e = addr / eb; e < (addr + n) / eb; ++e) t.written[e] = true;
  table_written_ += n;
}

// The depth unit's buffers from their DMA spaces: each one the programming reads or writes
// back wholly written, none other written; entries in range.
DepthInputs CommandProcessor::depth_inputs_from(const DatapathSetup& s) const {
  DepthInputs in;
  const std::uint64_t one = std::uint64_t{1} << s.cf;
  for (int b = 0; b < 4; ++b) {
    const TableDma& t = depth_dma_[b];
    const std::uint32_t space = kFirstDepthSpace + std::uint32_t(b);
    const bool need = b < 2 ? s.depth.holds(b) : b == 2 ? s.depth_in : s.depth_back;
    if (!need) {
      if (!t.bytes.empty())
        fail("BadDmaSpace",
             "DMA space {} was written but the programming neither reads nor writes it "
             "(DEPTH_TEST0/1, DEPTH_COMBINE, DEPTH_WRITE0/1, DEPTH_LAYERS)",
             space);
      continue;
    }
    if (t.bytes.empty() || std::find(t.written.begin(), t.written.end(), false) != t.written.end())
      fail("NoTable", "RENDER_START before DMA space {} (one entry per pixel) was wholly written",
           space);
    for (std::size_t i = 0; i < t.written.size(); ++i)
      for (int k = 0; k < kDepthInputPixelBytes[b] / 4; ++k) {
        const std::uint8_t* p = t.bytes.data() + i * std::size_t(kDepthInputPixelBytes[b]) + 4 * k;
        const std::uint32_t v = std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 |
                                std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24;
        const std::uint64_t max = b < 2 ? kMaxDepthCode : one;
        if (v > max)
          fail("BadTableEntry", "DMA space {} entry {} = {}: at most {} ({})", space, i, v, max,
               b < 2 ? "a 24-bit depth code" : "U1.color_frac");
        if (b < 2)
          in.depth[b].push_back(v);
        else
          (b == 2 ? in.colour_in : in.colour_back).push_back(std::int64_t(v));
      }
  }
  return in;
}

void CommandProcessor::start() {
  if (chip_) fail("BadSequence", "a second RENDER_START: one frame per stream");
  if (!(status_ & kStatusVolume))
    fail("NoVolume", "RENDER_START before the volume was loaded: {} of {} fetch units written",
         units_written_, unit_written_.size());
  ChipProgram p = program_from(regs_, tables_);
  if (cfg_.space_leaping_block > 0) {
    if (leap_.bytes.empty() ||
        std::find(leap_.written.begin(), leap_.written.end(), false) != leap_.written.end())
      fail("NoTable",
           "RENDER_START with space leaping on (space_leaping.block = {}) before the bitmap "
           "(DMA space {}) was wholly written",
           cfg_.space_leaping_block, static_cast<std::uint32_t>(DmaSpace::LeapBitmap));
    p.tables.leap = leap_.bytes;
  }
  p.tables.depth = depth_inputs_from(p.setup);
  chip_ = std::make_unique<Chip>(cfg_, std::move(p.setup), p.volume, std::move(p.tables));
  if (before_frame) before_frame(*chip_);
  const std::uint64_t ub = std::uint64_t(grid_.unit_bytes);
  const auto& u = grid_.units;
  chip_->load([&](int x, int y, int z) {
    const std::uint64_t i =
        (std::uint64_t(z) * std::uint64_t(u[1]) + std::uint64_t(y)) * std::uint64_t(u[0]) +
        std::uint64_t(x);
    return volume_.data() + i * ub;
  });
  const HostTimer t;
  report_ = chip_->run(vcd, progress);
  frame_cpu_ = t.cpu();
  frame_wall_ = t.wall();
  status_ |= kStatusDone;
}

std::vector<std::uint8_t> CommandProcessor::dma_read(link::PayloadReader& p) {
  const std::uint32_t space = p.u32("DMA space");
  const std::uint64_t addr = p.u64("DMA address");
  const std::uint32_t n = p.u32("DMA length");
  if (!chip_ || !done()) fail("BadSequence", "DMA_READ before the frame ran");
  if (n > link::kMaxPayload - 4)
    fail("BadLength", "DMA_READ of {} bytes: at most {} per packet", n, link::kMaxPayload - 4);
  const HostDriver& b = chip_->board();
  const memory::BlockLayout* l = nullptr;
  if (space == static_cast<std::uint32_t>(DmaSpace::Colour)) l = &b.image_layout();
  if (space == static_cast<std::uint32_t>(DmaSpace::Depth)) l = &b.depth_layout();
  // A depth buffer the chip wrote back (DEPTH_WRITE0/1): its stamps from its place.
  for (int k = 0; k < 2; ++k)
    if (space == kFirstDepthSpace + std::uint32_t(k) && chip_->setup().depth.writes(k))
      l = b.depth_input_layouts()[static_cast<std::size_t>(k)];
  if (!l)
    fail("BadDmaSpace",
         "DMA_READ from space {}: the colour (2) and depth (3) buffers are read, and the depth "
         "buffers D0 (13) and D1 (14) when the programming writes them (DEPTH_WRITE0/1)",
         space);
  // Stamp-ordered space: stamp (sx, sy) at (sy * nx + sx) * block_bytes.
  const memory::BlockGrid& g = l->grid();
  const std::uint64_t total =
      std::uint64_t(g.nx) * std::uint64_t(g.ny) * std::uint64_t(g.block_bytes);
  if (addr > total || n > total - addr)
    fail("BadDmaAddress", "DMA_READ of {} bytes at {}: the buffer is {} bytes", n, addr, total);
  std::vector<std::uint8_t> out = b.read_stamps(*l, addr, n);
  return out;
}

std::vector<std::uint8_t> CommandProcessor::execute(const link::Frame& f) {
  link::PayloadReader p(f);
  link::PayloadWriter w;
  switch (static_cast<link::Opcode>(f.opcode)) {
    case link::Opcode::WriteReg:
      if (p.left() == 0 || p.left() % 12)
        fail("Truncated",
             "WRITE_REG packet {}: {} payload bytes are not (u32 address, u64 value) pairs",
             f.sequence, p.left());
      while (p.left()) {
        const std::uint32_t a = p.u32("register address");
        write_register(a, p.u64("register value"));
      }
      break;
    case link::Opcode::DmaWrite:
      dma_write(p);
      break;
    case link::Opcode::RenderStart:
      start();
      break;
    case link::Opcode::StatusRead:
      w.u64(status_).u64(regs_[0]);  // STATUS, ID
      break;
    case link::Opcode::DmaRead:
      return dma_read(p);
    case link::Opcode::CounterRead: {
      const std::string j = chip().stats().to_json_string(chip().frame_stats(), -1);
      w.bytes(reinterpret_cast<const std::uint8_t*>(j.data()), j.size());
      break;
    }
    case link::Opcode::End:
      break;
    default:
      fail("UnknownOpcode", "opcode 0x{:04x}", f.opcode);
  }
  if (p.left() && f.opcode != static_cast<std::uint16_t>(link::Opcode::DmaWrite))
    fail("BadLength", "{} packet {}: {} unexpected payload bytes", link::opcode_name(f.opcode),
         f.sequence, p.left());
  return std::move(w.data());
}

}  // namespace vpsim::sequencer
