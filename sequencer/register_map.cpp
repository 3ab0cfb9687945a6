#include "sequencer/register_map.h"

#include "sequencer/host/datapath_setup.h"

namespace vpsim::sequencer {

namespace {
template <class T>
std::uint64_t u(T x) {
  return static_cast<std::uint64_t>(static_cast<std::int64_t>(x));
}
// Opcodes of combining unit `unit` (0, 1, 2 = final), 6 bits per channel.
std::uint64_t ops(const DatapathSetup& s, int unit) {
  std::uint64_t v = 0;
  for (int c = 0; c < 4; ++c)
    v |= std::uint64_t(s.cls.ops[std::size_t(unit)][std::size_t(c)]) << (6 * c);
  return v;
}
std::uint64_t lut_size(const DatapathSetup& s, int leaf) {
  if (leaf >= s.leaves) return 0;
  return u(leaf == 0 ? s.classifier.size() : s.leaf_classifier[std::size_t(leaf - 1)].size());
}

// The host's value of a register: an expression of the programming s and the volume format v.
#define H(expr)                               \
  []([[maybe_unused]] const DatapathSetup& s, \
     [[maybe_unused]] const VolumeFormat& v) -> std::uint64_t { return expr; }

// Map order = the command processor's register-file index. docs/command-stream.md has the
// same table.
const std::vector<RegisterInfo> kMap = {
    {ID, "ID", 64, false, "0x5650313000000002 (\"VP10\", stream version 2)", nullptr},
    {STATUS, "STATUS", 64, false, "bit 0 volume loaded, bit 1 frame done", nullptr},
    {VOLUME_X, "VOLUME_X", 32, false, "U32: voxels along x (unpermuted)", H(v.dims[0])},
    {VOLUME_Y, "VOLUME_Y", 32, false, "U32: voxels along y", H(v.dims[1])},
    {VOLUME_Z, "VOLUME_Z", 32, false, "U32: voxels along z", H(v.dims[2])},
    {VOXEL_BITS, "VOXEL_BITS", 6, false, "8, 16 or 32: bits per voxel word", H(v.word_bits)},
    {IMAGE_WIDTH, "IMAGE_WIDTH", 32, false, "U32: pixels (last_column of Fig. 6)",
     H(s.view.last_column)},
    {IMAGE_HEIGHT, "IMAGE_HEIGHT", 32, false, "U32: pixels (last_row)", H(s.view.last_row)},
    {SLICES, "SLICES", 32, false, "U32: sample slices (last_slice)", H(s.view.last_slice)},
    {PERMUTATION, "PERMUTATION", 6, false, "bits 2i+1..2i: the voxel axis of permuted axis i",
     H(u(s.view.axis[0] | s.view.axis[1] << 2 | s.view.axis[2] << 4))},
    {FLIP_Z, "FLIP_Z", 1, false, "1: z_v runs backwards (z_v = N - 1 - voxel)", H(s.view.flip[2])},
    {SUBVOL_BASE_X, "SUBVOL_BASE_X", 32, false,
     "U32: the active sub-volume's first voxel along x, 0..VOLUME_X - 1", H(s.view.volume_base[0])},
    {SUBVOL_BASE_Y, "SUBVOL_BASE_Y", 32, false, "U32: along y, 0..VOLUME_Y - 1",
     H(s.view.volume_base[1])},
    {SUBVOL_BASE_Z, "SUBVOL_BASE_Z", 32, false, "U32: along z, 0..VOLUME_Z - 1",
     H(s.view.volume_base[2])},
    {SUBVOL_X, "SUBVOL_X", 32, false,
     "U32: the active sub-volume's voxels along x, 1..VOLUME_X - SUBVOL_BASE_X",
     H(s.view.volume_dims[0])},
    {SUBVOL_Y, "SUBVOL_Y", 32, false, "U32: along y, 1..VOLUME_Y - SUBVOL_BASE_Y",
     H(s.view.volume_dims[1])},
    {SUBVOL_Z, "SUBVOL_Z", 32, false, "U32: along z, 1..VOLUME_Z - SUBVOL_BASE_Z",
     H(s.view.volume_dims[2])},
    {ORIGIN_XV, "ORIGIN_XV", 64, true, "S44.20 (position_frac)", H(u(s.ox))},
    {ORIGIN_YV, "ORIGIN_YV", 64, true, "S44.20 (position_frac)", H(u(s.oy))},
    {ORIGIN_ZV, "ORIGIN_ZV", 64, true, "S44.20 (position_frac)", H(u(s.oz))},
    {DXV_XS, "DXV_XS", 64, true, "S44.20 (position_frac)", H(u(s.dxx))},
    {DXV_YS, "DXV_YS", 64, true, "S44.20 (position_frac)", H(u(s.dxy))},
    {DXV_ZS, "DXV_ZS", 64, true, "S44.20 (position_frac)", H(u(s.dxz))},
    {DYV_XS, "DYV_XS", 64, true, "S44.20 (position_frac)", H(u(s.dyx))},
    {DYV_YS, "DYV_YS", 64, true, "S44.20 (position_frac)", H(u(s.dyy))},
    {DYV_ZS, "DYV_ZS", 64, true, "S44.20 (position_frac)", H(u(s.dyz))},
    {DZV_ZS, "DZV_ZS", 64, true, "S44.20 (position_frac)", H(u(s.dzz))},
    {DEPTH0, "DEPTH0", 64, true, "S24.40 (depth_frac)", H(u(s.d0))},
    {DDEPTH_XS, "DDEPTH_XS", 64, true, "S24.40 (depth_frac)", H(u(s.dDx))},
    {DDEPTH_YS, "DDEPTH_YS", 64, true, "S24.40 (depth_frac)", H(u(s.dDy))},
    {DDEPTH_ZS, "DDEPTH_ZS", 64, true, "S24.40 (depth_frac)", H(u(s.dDz))},
    {FAR_DEPTH, "FAR_DEPTH", 32, false, "U32: depth code of rays that record none",
     H(u(s.far_code))},
    {BORDER_MODE, "BORDER_MODE", 1, false, "0 value, 1 edge", H(s.border_edge)},
    {BORDER_VALUE, "BORDER_VALUE", 32, false, "U32: the voxel word of the border (mode value)",
     H(s.border_word)},
    {CROP_ENABLE, "CROP_ENABLE", 1, false, "0 off, 1 on", H(s.crop)},
    {CROP_LO_X, "CROP_LO_X", 64, true, "S44.20, unpermuted, inclusive", H(u(s.crop_lo[0]))},
    {CROP_LO_Y, "CROP_LO_Y", 64, true, "S44.20, unpermuted, inclusive", H(u(s.crop_lo[1]))},
    {CROP_LO_Z, "CROP_LO_Z", 64, true, "S44.20, unpermuted, inclusive", H(u(s.crop_lo[2]))},
    {CROP_HI_X, "CROP_HI_X", 64, true, "S44.20", H(u(s.crop_hi[0]))},
    {CROP_HI_Y, "CROP_HI_Y", 64, true, "S44.20", H(u(s.crop_hi[1]))},
    {CROP_HI_Z, "CROP_HI_Z", 64, true, "S44.20", H(u(s.crop_hi[2]))},
    {CROP_FUNCTION, "CROP_FUNCTION", 8, false,
     "U8 truth table: bit x + 2y + 4z is the crop's result when the slab tests are x, y, z",
     H(s.crop_function)},
    {CUT_PLANES, "CUT_PLANES", 3, false, "U3: cut planes in use, 0..4", H(u(s.cut_planes))},
    {0x800, "CUT0_NX", 22, true, "S2.20: unit normal, unpermuted x", H(u(s.cut[0].n[0]))},
    {0x808, "CUT0_NY", 22, true, "S2.20", H(u(s.cut[0].n[1]))},
    {0x810, "CUT0_NZ", 22, true, "S2.20", H(u(s.cut[0].n[2]))},
    {0x818, "CUT0_D", 64, true, "S44.20: distance of the plane from the origin", H(u(s.cut[0].d))},
    {0x820, "CUT0_T", 64, true, "U44.20: thickness", H(u(s.cut[0].t))},
    {0x828, "CUT0_R", 25, false, "U9.16: 1/falloff (0: a hard edge)", H(u(s.cut[0].r))},
    {0x830, "CUT0_KEEP", 1, false, "1 keep inside, 0 keep outside", H(s.cut[0].keep_inside)},
    {0x840, "CUT1_NX", 22, true, "S2.20: unit normal, unpermuted x", H(u(s.cut[1].n[0]))},
    {0x848, "CUT1_NY", 22, true, "S2.20", H(u(s.cut[1].n[1]))},
    {0x850, "CUT1_NZ", 22, true, "S2.20", H(u(s.cut[1].n[2]))},
    {0x858, "CUT1_D", 64, true, "S44.20: distance of the plane from the origin", H(u(s.cut[1].d))},
    {0x860, "CUT1_T", 64, true, "U44.20: thickness", H(u(s.cut[1].t))},
    {0x868, "CUT1_R", 25, false, "U9.16: 1/falloff (0: a hard edge)", H(u(s.cut[1].r))},
    {0x870, "CUT1_KEEP", 1, false, "1 keep inside, 0 keep outside", H(s.cut[1].keep_inside)},
    {0x880, "CUT2_NX", 22, true, "S2.20: unit normal, unpermuted x", H(u(s.cut[2].n[0]))},
    {0x888, "CUT2_NY", 22, true, "S2.20", H(u(s.cut[2].n[1]))},
    {0x890, "CUT2_NZ", 22, true, "S2.20", H(u(s.cut[2].n[2]))},
    {0x898, "CUT2_D", 64, true, "S44.20: distance of the plane from the origin", H(u(s.cut[2].d))},
    {0x8a0, "CUT2_T", 64, true, "U44.20: thickness", H(u(s.cut[2].t))},
    {0x8a8, "CUT2_R", 25, false, "U9.16: 1/falloff (0: a hard edge)", H(u(s.cut[2].r))},
    {0x8b0, "CUT2_KEEP", 1, false, "1 keep inside, 0 keep outside", H(s.cut[2].keep_inside)},
    {0x8c0, "CUT3_NX", 22, true, "S2.20: unit normal, unpermuted x", H(u(s.cut[3].n[0]))},
    {0x8c8, "CUT3_NY", 22, true, "S2.20", H(u(s.cut[3].n[1]))},
    {0x8d0, "CUT3_NZ", 22, true, "S2.20", H(u(s.cut[3].n[2]))},
    {0x8d8, "CUT3_D", 64, true, "S44.20: distance of the plane from the origin", H(u(s.cut[3].d))},
    {0x8e0, "CUT3_T", 64, true, "U44.20: thickness", H(u(s.cut[3].t))},
    {0x8e8, "CUT3_R", 25, false, "U9.16: 1/falloff (0: a hard edge)", H(u(s.cut[3].r))},
    {0x8f0, "CUT3_KEEP", 1, false, "1 keep inside, 0 keep outside", H(s.cut[3].keep_inside)},
    {POSITION_FRAC, "POSITION_FRAC", 6, false,
     "U6: datapath width position_frac (docs/datapath.md)", H(u(s.cfg.position_frac))},
    {DEPTH_FRAC, "DEPTH_FRAC", 6, false, "U6: datapath width depth_frac (docs/datapath.md)",
     H(u(s.cfg.depth_frac))},
    {WEIGHT_BITS, "WEIGHT_BITS", 5, false, "U5: datapath width weight_bits (docs/datapath.md)",
     H(u(s.cfg.weight_bits))},
    {INTERP_EXTRA_FRAC, "INTERP_EXTRA_FRAC", 4, false,
     "U4: datapath width interp_extra_frac (docs/datapath.md)", H(u(s.cfg.interp_extra_frac))},
    {COLOR_FRAC, "COLOR_FRAC", 5, false, "U5: datapath width color_frac (docs/datapath.md)",
     H(u(s.cfg.color_frac))},
    {OPACITY_INDEX_BITS, "OPACITY_INDEX_BITS", 5, false,
     "U5: datapath width opacity_index_bits (docs/datapath.md)", H(u(s.cfg.opacity_index_bits))},
    {GCORR_FRAC, "GCORR_FRAC", 5, false, "U5: datapath width gcorr_frac (docs/datapath.md)",
     H(u(s.cfg.gcorr_frac))},
    {RMAP_SIZE, "RMAP_SIZE", 7, false, "U7: datapath width rmap_size (docs/datapath.md)",
     H(u(s.cfg.rmap_size))},
    {RMAP_BILINEAR, "RMAP_BILINEAR", 1, false,
     "U1: datapath width rmap_bilinear (docs/datapath.md)", H(u(s.cfg.rmap_bilinear))},
    {RMAP_FRAC, "RMAP_FRAC", 5, false, "U5: datapath width rmap_frac (docs/datapath.md)",
     H(u(s.cfg.rmap_frac))},
    {RMAP_COORD_FRAC, "RMAP_COORD_FRAC", 4, false,
     "U4: datapath width rmap_coord_frac (docs/datapath.md)", H(u(s.cfg.rmap_coord_frac))},
    {GM_TABLE_SIZE, "GM_TABLE_SIZE", 13, false,
     "U13: datapath width gm_table_size (docs/datapath.md)", H(u(s.cfg.gm_table_size))},
    {SUM_BITS, "SUM_BITS", 6, false, "U6: datapath width sum_bits (docs/datapath.md)",
     H(u(s.cfg.sum_bits))},
    {COUNT_BITS, "COUNT_BITS", 6, false, "U6: datapath width count_bits (docs/datapath.md)",
     H(u(s.cfg.count_bits))},
    {ERT_THRESHOLD_BITS, "ERT_THRESHOLD_BITS", 5, false,
     "U5: datapath width ert_threshold_bits (docs/datapath.md)", H(u(s.cfg.ert_threshold_bits))},
    {DEPTH_BITS, "DEPTH_BITS", 5, false, "U5: datapath width depth_bits (docs/datapath.md)",
     H(u(s.cfg.depth_bits))},
    {OUTPUT_BITS, "OUTPUT_BITS", 5, false, "U5: datapath width output_bits (docs/datapath.md)",
     H(u(s.cfg.output_bits))},
    {FIELD_POS, "FIELD0_POS", 5, false, "U5: lowest bit of the field in the voxel word",
     H(u(s.field.position))},
    {FIELD_BITS, "FIELD0_BITS", 5, false, "U5: field width, 4..16", H(u(s.field.bits))},
    {FIELD_FRACTION, "FIELD0_FRACTION", 1, false, "1 unsigned fraction, 0 unsigned integer",
     H(u(s.field.fraction))},
    {FIELD_POS + 0x18, "FIELD1_POS", 5, false, "U5: lowest bit of the field in the voxel word",
     H(u(s.leaves > 1 ? s.leaf_fields[0].position : 0))},
    {FIELD_BITS + 0x18, "FIELD1_BITS", 5, false, "U5: field width, 4..16",
     H(u(s.leaves > 1 ? s.leaf_fields[0].bits : 0))},
    {FIELD_FRACTION + 0x18, "FIELD1_FRACTION", 1, false, "1 unsigned fraction, 0 unsigned integer",
     H(u(s.leaves > 1 ? s.leaf_fields[0].fraction : 0))},
    {FIELD_POS + 0x30, "FIELD2_POS", 5, false, "U5: lowest bit of the field in the voxel word",
     H(u(s.leaves > 2 ? s.leaf_fields[1].position : 0))},
    {FIELD_BITS + 0x30, "FIELD2_BITS", 5, false, "U5: field width, 4..16",
     H(u(s.leaves > 2 ? s.leaf_fields[1].bits : 0))},
    {FIELD_FRACTION + 0x30, "FIELD2_FRACTION", 1, false, "1 unsigned fraction, 0 unsigned integer",
     H(u(s.leaves > 2 ? s.leaf_fields[1].fraction : 0))},
    {FIELD_POS + 0x48, "FIELD3_POS", 5, false, "U5: lowest bit of the field in the voxel word",
     H(u(s.leaves > 3 ? s.leaf_fields[2].position : 0))},
    {FIELD_BITS + 0x48, "FIELD3_BITS", 5, false, "U5: field width, 4..16",
     H(u(s.leaves > 3 ? s.leaf_fields[2].bits : 0))},
    {FIELD_FRACTION + 0x48, "FIELD3_FRACTION", 1, false, "1 unsigned fraction, 0 unsigned integer",
     H(u(s.leaves > 3 ? s.leaf_fields[2].fraction : 0))},
    {FIELD_POS + 0x60, "FIELDG_POS", 5, false, "U5: lowest bit of the field in the voxel word",
     H(u(s.grad_field.position))},
    {FIELD_BITS + 0x60, "FIELDG_BITS", 5, false, "U5: field width, 4..16", H(u(s.grad_field.bits))},
    {FIELD_FRACTION + 0x60, "FIELDG_FRACTION", 1, false, "1 unsigned fraction, 0 unsigned integer",
     H(u(s.grad_field.fraction))},
    {LEAVES, "LEAVES", 3, false, "1..4: classified fields", H(u(s.leaves))},
    {CLASSIFY_FIRST, "CLASSIFY_FIRST", 1, false, "1 classify voxels, then interpolate",
     H(s.classify_first)},
    {CF_WEIGHTED, "CF_WEIGHTED", 1, false, "1 classify-first interpolates alpha-weighted colour",
     H(s.cf_weighted)},
    {FORWARD_GRADIENT, "FORWARD_GRADIENT", 1, false, "0 central, 1 forward difference",
     H(s.forward_gradient)},
    {COMBINE_OPS, "COMBINE_OPS_0", 24, false, "bits 6c+5..6c: CombineOp of channel c (R, G, B, A)",
     H(ops(s, 0))},
    {COMBINE_OPS + 0x8, "COMBINE_OPS_1", 24, false,
     "bits 6c+5..6c: CombineOp of channel c (R, G, B, A)", H(ops(s, 1))},
    {COMBINE_OPS + 0x10, "COMBINE_OPS_FINAL", 24, false,
     "bits 6c+5..6c: CombineOp of channel c (R, G, B, A)", H(ops(s, 2))},
    {LUT_SIZE, "LUT_SIZE_0", 13, false, "U13: entries of leaf 0's table (0: no leaf)",
     H(lut_size(s, 0))},
    {LUT_SIZE + 0x8, "LUT_SIZE_1", 13, false, "U13: entries of leaf 1's table (0: no leaf)",
     H(lut_size(s, 1))},
    {LUT_SIZE + 0x10, "LUT_SIZE_2", 13, false, "U13: entries of leaf 2's table (0: no leaf)",
     H(lut_size(s, 2))},
    {LUT_SIZE + 0x18, "LUT_SIZE_3", 13, false, "U13: entries of leaf 3's table (0: no leaf)",
     H(lut_size(s, 3))},
    {OPACITY_CORRECT, "OPACITY_CORRECT", 1, false, "1 the opacity-correction table is applied",
     H(s.correct)},
    {SHADE, "SHADE", 1, false, "1 Phong shading through the reflectance maps", H(s.shade)},
    {GCORR_DIAGONAL, "GCORR_DIAGONAL", 1, false, "1 G is diagonal (3 multiplies)",
     H(s.gcorr.diagonal())},
    {GCORR_00, "GCORR_00", 32, true, "S.gcorr_frac: G' coefficient (row, column)",
     H(u(s.gcorr.coefficient(0, 0)))},
    {GCORR_01, "GCORR_01", 32, true, "S.gcorr_frac: G' coefficient (row, column)",
     H(u(s.gcorr.coefficient(0, 1)))},
    {GCORR_02, "GCORR_02", 32, true, "S.gcorr_frac: G' coefficient (row, column)",
     H(u(s.gcorr.coefficient(0, 2)))},
    {GCORR_11, "GCORR_11", 32, true, "S.gcorr_frac: G' coefficient (row, column)",
     H(u(s.gcorr.coefficient(1, 1)))},
    {GCORR_12, "GCORR_12", 32, true, "S.gcorr_frac: G' coefficient (row, column)",
     H(u(s.gcorr.coefficient(1, 2)))},
    {GCORR_22, "GCORR_22", 32, true, "S.gcorr_frac: G' coefficient (row, column)",
     H(u(s.gcorr.coefficient(2, 2)))},
    {MATERIAL_EMISSIVE, "MATERIAL_EMISSIVE", 24, false, "U4.rmap_frac", H(u(s.material.emissive))},
    {MATERIAL_DIFFUSE, "MATERIAL_DIFFUSE", 24, false, "U4.rmap_frac", H(u(s.material.diffuse))},
    {MATERIAL_SPECULAR, "MATERIAL_SPECULAR", 24, false, "U4.rmap_frac", H(u(s.material.specular))},
    {SPECULAR_R, "SPECULAR_R", 32, false, "U.color_frac: specular colour", H(u(s.spec_color[0]))},
    {SPECULAR_G, "SPECULAR_G", 32, false, "U.color_frac: specular colour", H(u(s.spec_color[1]))},
    {SPECULAR_B, "SPECULAR_B", 32, false, "U.color_frac: specular colour", H(u(s.spec_color[2]))},
    {GM_MODULATE, "GM_MODULATE", 4, false, "bit 0 opacity, 1 emissive, 2 diffuse, 3 specular",
     H(u(s.gm.opacity | s.gm.emissive << 1 | s.gm.diffuse << 2 | s.gm.specular << 3))},
    {GM_K_MANT, "GM_K_MANT", 25, false, "U1.24: mantissa of K (u = M K)", H(u(s.gmu.k_mant()))},
    {GM_K_EXP, "GM_K_EXP", 16, true, "S16: exponent of K", H(u(s.gmu.k_exp()))},
    {FILTER_ENABLE, "FILTER_ENABLE", 3, false,
     "bit 0 gradient magnitude, 1 sample alpha, 2 accumulated alpha",
     H(u(s.filters.gm | s.filters.alpha << 1 | s.filters.acc << 2))},
    {FILTER_GM_LO, "FILTER_GM_LO", 64, true,
     "S: u (16 fraction bits) or alpha U1.color_frac, inclusive", H(u(s.filters.gm_lo))},
    {FILTER_GM_HI, "FILTER_GM_HI", 64, true,
     "S: u (16 fraction bits) or alpha U1.color_frac, inclusive", H(u(s.filters.gm_hi))},
    {FILTER_ALPHA_LO, "FILTER_ALPHA_LO", 64, true,
     "S: u (16 fraction bits) or alpha U1.color_frac, inclusive", H(u(s.filters.alpha_lo))},
    {FILTER_ALPHA_HI, "FILTER_ALPHA_HI", 64, true,
     "S: u (16 fraction bits) or alpha U1.color_frac, inclusive", H(u(s.filters.alpha_hi))},
    {FILTER_ACC_LO, "FILTER_ACC_LO", 64, true,
     "S: u (16 fraction bits) or alpha U1.color_frac, inclusive", H(u(s.filters.acc_lo))},
    {FILTER_ACC_HI, "FILTER_ACC_HI", 64, true,
     "S: u (16 fraction bits) or alpha U1.color_frac, inclusive", H(u(s.filters.acc_hi))},
    {BLEND_MODE, "BLEND_MODE", 3, false,
     "0 front-to-back, 1 back-to-front, 2 MIP, 3 MinIP, 4 sum and count, 5 none, 6 replace",
     H(u(static_cast<int>(s.comp.mode)))},
    {BLEND_WEIGHTED, "BLEND_WEIGHTED", 1, false, "1 opacity-weighted colour", H(s.comp.weighted)},
    {BLEND_CHANNEL, "BLEND_CHANNEL", 2, false, "MIP/MinIP channel (0 R .. 3 A)", H(u(s.comp.ext))},
    {ERT_ENABLE, "ERT_ENABLE", 1, false, "1 early ray termination", H(s.comp.ert)},
    {ERT_THRESHOLD, "ERT_THRESHOLD", 16, false, "U.ert_threshold_bits: accumulated alpha threshold",
     H(u(s.comp.ert_code))},
    {DEPTH_MODE, "DEPTH_MODE", 1, false, "0 first non-zero sample, 1 termination",
     H(u(static_cast<int>(s.comp.depth_mode)))},
    {LAST_BLEND_MODE, "LAST_BLEND_MODE", 3, false,
     "last blend of colour_back: 0 front to back, 1 front to back unweighted, 2 back to front, "
     "3 back to front unweighted, 4 replace, 5 none; 6, 7 are refused",
     H(u(static_cast<int>(s.last_blend)))},
    // Face filter block.
    {FILTER_FACE, "FILTER_FACE", 2, false,
     "0 off, 1 front (D·z_s step > 0), 2 back (< 0); 3 is refused",
     H(u(static_cast<int>(s.filters.face)))},
    {DEPTH_TEST0, "DEPTH_TEST0", 3, false,
     "D0 test: 0 never, 1 <, 2 <=, 3 =, 4 >=, 5 >, 6 !=, 7 always",
     H(u(static_cast<int>(s.depth.test[0])))},
    {DEPTH_TEST1, "DEPTH_TEST1", 3, false, "D1 test (as DEPTH_TEST0)",
     H(u(static_cast<int>(s.depth.test[1])))},
    {DEPTH_COMBINE, "DEPTH_COMBINE", 2, false, "0 all, 1 and, 2 or, 3 xor",
     H(u(static_cast<int>(s.depth.combine)))},
    {DEPTH_WRITE0, "DEPTH_WRITE0", 2, false, "D0 write filter: 0 none, 1 first hit, 2 termination",
     H(u(static_cast<int>(s.depth.write[0])))},
    {DEPTH_WRITE1, "DEPTH_WRITE1", 2, false, "D1 write filter (as DEPTH_WRITE0)",
     H(u(static_cast<int>(s.depth.write[1])))},
    {DEPTH_GROWS, "DEPTH_GROWS", 1, false,
     "1 the sample depth grows along the traversal (the stop rule's direction)",
     H(s.depth.depth_grows)},
    {DEPTH_LAYERS, "DEPTH_LAYERS", 2, false, "bit 0 colour_in, bit 1 colour_back sent (DMA 15, 16)",
     H(u((s.depth_in ? 1 : 0) | (s.depth_back ? 2 : 0)))},
};
#undef H
}  // namespace

const std::vector<RegisterInfo>& register_map() {
  return kMap;
}

std::size_t register_index(std::uint32_t address) {
  for (std::size_t i = 0; i < kMap.size(); ++i)
    if (kMap[i].address == address) return i;
  return kMap.size();
}

std::vector<std::pair<std::uint32_t, std::uint64_t>> registers_of(const DatapathSetup& s,
                                                                  const VolumeFormat& v) {
  std::vector<std::pair<std::uint32_t, std::uint64_t>> out;
  for (const RegisterInfo& r : kMap)
    if (r.host) out.emplace_back(r.address, r.host(s, v));
  return out;
}

const char* table_space_name(std::uint32_t space) {
  static const char* names[] = {"classification table 0",   "classification table 1",
                                "classification table 2",   "classification table 3",
                                "opacity-correction table", "gradient-magnitude modulation table",
                                "diffuse reflectance map",  "specular reflectance map"};
  return space >= kFirstTableSpace && space <= kLastTableSpace ? names[space - kFirstTableSpace]
                                                               : "no table";
}

}  // namespace vpsim::sequencer
