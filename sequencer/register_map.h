// The command stream's register map and DMA spaces (docs/command-stream.md, "Register map",
// "DMA spaces"): one table of register descriptors (address, name, width, signedness, format)
// that the host's encoder and the chip's command decoder both read.
//
// The host side takes each register's value from its programming through the descriptor's
// `host` function (registers_of); the chip side checks every write against the descriptor's
// width (RegisterRange) and, at RENDER_START, rebuilds its datapath programming from the
// register file's values and the tables' DMA bytes (command_processor.cpp, program_from):
// it never sees the host's DatapathSetup.
//
// Adding a register: an address below, a row in kMap (register_map.cpp) with the host's value,
// a line in program_from (command_processor.cpp) that sets the chip's field from it, and a row
// in docs/command-stream.md's table.
#pragma once

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

namespace vpsim::sequencer {

struct DatapathSetup;

// The volume the chip is built for: voxel dimensions (unpermuted) and word size (the
// VOLUME_X/Y/Z and VOXEL_BITS registers).
struct VolumeFormat {
  std::array<int, 3> dims{0, 0, 0};
  int word_bits = 16;
};

// DMA address spaces. Tables: entry i at byte offset i x entry bytes (kTableEntryBytes).
enum class DmaSpace : std::uint32_t {
  Volume = 1,
  Colour = 2,
  Depth = 3,
  Lut0 = 4,  // classification table of leaf 0 (4..7: leaves 0..3)
  Lut1 = 5,
  Lut2 = 6,
  Lut3 = 7,
  Opacity = 8,       // opacity-correction table
  Modulation = 9,    // gradient-magnitude modulation table
  RmapDiffuse = 10,  // emissive+diffuse reflectance map
  RmapSpecular = 11,
  LeapBitmap = 12,  // space leaping: one byte (0 or 1) per block, x fastest
  // The depth unit's input buffers, entry i = pixel i (row-major from the top-left) at byte
  // offset i x kDepthInputPixelBytes: D0, D1 (24-bit codes as u32), colour_in, colour_back
  // (4 x u32 U1.color_frac codes R, G, B, A).
  DepthIn0 = 13,
  DepthIn1 = 14,
  ColourIn = 15,
  ColourBack = 16,
};
inline constexpr std::uint32_t kFirstDepthSpace = 13, kLastDepthSpace = 16;
inline constexpr std::uint32_t kFirstTableSpace = 4, kLastTableSpace = 11;
// Bytes of one entry per table space (index space - kFirstTableSpace): classification
// R, G, B (8 bits each) and A (12 bits, u16 little-endian); opacity U1.color_frac as u32;
// modulation U1.12 as u16; reflectance texels U4.rmap_frac as u32.
inline constexpr int kTableEntryBytes[8] = {5, 5, 5, 5, 4, 2, 4, 4};
const char* table_space_name(std::uint32_t space);

inline constexpr std::uint64_t kChipId = 0x5650313000000002;  // "VP10", stream version 2
// STATUS bits.
inline constexpr std::uint64_t kStatusVolume = 1, kStatusDone = 2;

inline constexpr std::uint32_t kCutStride = 0x40;  // cut plane k: CUT0_* + k * kCutStride

// Register addresses (byte addresses of 64-bit registers).
enum Reg : std::uint32_t {
  ID = 0x000,
  STATUS = 0x008,
  // Geometry: the volume and the image.
  VOLUME_X = 0x010,
  VOLUME_Y = 0x018,
  VOLUME_Z = 0x020,
  VOXEL_BITS = 0x028,
  IMAGE_WIDTH = 0x030,
  IMAGE_HEIGHT = 0x038,
  SLICES = 0x040,
  PERMUTATION = 0x048,
  FLIP_Z = 0x050,
  // Active sub-volume: its first voxel in the stored VOLUME_X/Y/Z volume and its size (the
  // box the view's voxel coordinates, the fetch and the border see).
  SUBVOL_BASE_X = 0x058,
  SUBVOL_BASE_Y = 0x060,
  SUBVOL_BASE_Z = 0x068,
  SUBVOL_X = 0x070,
  SUBVOL_Y = 0x078,
  SUBVOL_Z = 0x080,
  // DDA (Fig. 6).
  ORIGIN_XV = 0x100,
  ORIGIN_YV = 0x108,
  ORIGIN_ZV = 0x110,
  DXV_XS = 0x118,
  DXV_YS = 0x120,
  DXV_ZS = 0x128,
  DYV_XS = 0x130,
  DYV_YS = 0x138,
  DYV_ZS = 0x140,
  DZV_ZS = 0x148,
  DEPTH0 = 0x150,
  DDEPTH_XS = 0x158,
  DDEPTH_YS = 0x160,
  DDEPTH_ZS = 0x168,
  FAR_DEPTH = 0x170,
  BORDER_MODE = 0x200,
  BORDER_VALUE = 0x208,
  CROP_ENABLE = 0x300,
  CROP_LO_X = 0x308,
  CROP_LO_Y = 0x310,
  CROP_LO_Z = 0x318,
  CROP_HI_X = 0x320,
  CROP_HI_Y = 0x328,
  CROP_HI_Z = 0x330,
  CROP_FUNCTION = 0x338,  // the crop's truth table over the three slab tests
  CUT_PLANES = 0x340,     // cut planes in use, 0..4
  // Cut plane 0: normal, distance, thickness, 1/falloff, keep inside; plane k (0..3) at
  // these addresses + k * kCutStride.
  CUT0_NX = 0x800,
  CUT0_NY = 0x808,
  CUT0_NZ = 0x810,
  CUT0_D = 0x818,
  CUT0_T = 0x820,
  CUT0_R = 0x828,
  CUT0_KEEP = 0x830,
  // Datapath widths (pipelines::DatapathConfig).
  POSITION_FRAC = 0x400,
  DEPTH_FRAC = 0x408,
  WEIGHT_BITS = 0x410,
  INTERP_EXTRA_FRAC = 0x418,
  COLOR_FRAC = 0x420,
  OPACITY_INDEX_BITS = 0x428,
  GCORR_FRAC = 0x430,
  RMAP_SIZE = 0x438,
  RMAP_BILINEAR = 0x440,
  RMAP_FRAC = 0x448,
  RMAP_COORD_FRAC = 0x450,
  GM_TABLE_SIZE = 0x458,
  SUM_BITS = 0x460,
  COUNT_BITS = 0x468,
  ERT_THRESHOLD_BITS = 0x470,
  DEPTH_BITS = 0x478,
  OUTPUT_BITS = 0x480,
  // Field extractors: leaf k (0..3) at FIELD_POS + 0x18 k, the gradient field at k = 4.
  FIELD_POS = 0x500,
  FIELD_BITS = 0x508,
  FIELD_FRACTION = 0x510,
  // Classification.
  LEAVES = 0x580,
  CLASSIFY_FIRST = 0x588,
  CF_WEIGHTED = 0x590,
  FORWARD_GRADIENT = 0x598,
  COMBINE_OPS = 0x5a0,  // units 0, 1, final at + 8 u
  LUT_SIZE = 0x5b8,     // leaf l at + 8 l
  // Opacity correction, gradient correction, illumination.
  OPACITY_CORRECT = 0x600,
  SHADE = 0x608,
  GCORR_DIAGONAL = 0x610,
  GCORR_00 = 0x618,
  GCORR_01 = 0x620,
  GCORR_02 = 0x628,
  GCORR_11 = 0x630,
  GCORR_12 = 0x638,
  GCORR_22 = 0x640,
  MATERIAL_EMISSIVE = 0x648,
  MATERIAL_DIFFUSE = 0x650,
  MATERIAL_SPECULAR = 0x658,
  SPECULAR_R = 0x660,
  SPECULAR_G = 0x668,
  SPECULAR_B = 0x670,
  // Gradient magnitude and the sample filters.
  GM_MODULATE = 0x680,  // bit 0 opacity, 1 emissive, 2 diffuse, 3 specular
  GM_K_MANT = 0x688,
  GM_K_EXP = 0x690,
  FILTER_ENABLE = 0x6c0,  // bit 0 gradient magnitude, 1 sample alpha, 2 accumulated alpha
  FILTER_GM_LO = 0x6c8,
  FILTER_GM_HI = 0x6d0,
  FILTER_ALPHA_LO = 0x6d8,
  FILTER_ALPHA_HI = 0x6e0,
  FILTER_ACC_LO = 0x6e8,
  FILTER_ACC_HI = 0x6f0,
  // Compositor.
  BLEND_MODE = 0x740,
  BLEND_WEIGHTED = 0x748,
  BLEND_CHANNEL = 0x750,
  ERT_ENABLE = 0x758,
  ERT_THRESHOLD = 0x760,
  DEPTH_MODE = 0x768,
  LAST_BLEND_MODE = 0x770,  // sim/scene.h LastBlend: 0 front_to_back .. 5 none (colour_back)
  // Face filter block.
  FILTER_FACE = 0x900,  // 0 off, 1 front, 2 back
  // Depth unit (pipelines/depth_test.h; the buffers by DMA spaces 13..16).
  DEPTH_TEST0 = 0xa00,  // D0's test, D1's at DEPTH_TEST1
  DEPTH_TEST1 = 0xa08,
  DEPTH_COMBINE = 0xa10,
  DEPTH_WRITE0 = 0xa18,  // D0's write filter, D1's at DEPTH_WRITE1
  DEPTH_WRITE1 = 0xa20,
  DEPTH_GROWS = 0xa28,
  DEPTH_LAYERS = 0xa30,  // bit 0 colour_in, bit 1 colour_back
};

struct RegisterInfo {
  std::uint32_t address;
  const char* name;
  int width;  // bits
  bool is_signed;
  const char* format;  // as docs/command-stream.md writes it
  // The host's value (its programming and the volume's format); nullptr: read-only.
  std::uint64_t (*host)(const DatapathSetup&, const VolumeFormat&);
};

// The map in address order.
const std::vector<RegisterInfo>& register_map();
// Index of `address` in register_map(), or register_map().size() if none.
std::size_t register_index(std::uint32_t address);

// The host's register writes for programming `s` of a volume of format `v`, in map order.
std::vector<std::pair<std::uint32_t, std::uint64_t>> registers_of(const DatapathSetup& s,
                                                                  const VolumeFormat& v);

}  // namespace vpsim::sequencer
