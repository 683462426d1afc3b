#pragma once
// A lazily built, tiled, mip-mapped copy of the world texture for the CAMERA images.
//
// Evaluating WorldTexture::color_at for every camera pixel costs ~145 ns; the same ground is
// seen by many pixels of many consecutive frames. The cache stores the texture on texel grids in
// city coordinates: level 0 has texels of `level0_texel_m` (1 cm), each level is 2x coarser.
// Texel (i, j) of level L is color_at((i + 0.5) s, (j + 0.5) s, s) with s the level's texel size,
// i.e. the analytic texture box-filtered over the texel itself. Texels are grouped into square
// tiles, filled on first use. A tile's content depends only on its (level, tile x, tile y), so
// the cache never changes a result: an evicted tile, a tile filled by another thread or a tile
// computed into scratch memory because the budget is exhausted hold the same values.
//
// Thread safety: sample() may be called from any number of threads at once (lock-free tile
// table, one filler per tile, others wait for it). evict_unused_before() and set_epoch() must
// not run concurrently with sample().
//
// The truth is untouched: WorldTexture::color_at stays the definition of the world; this class
// is only a pre-filtered resampling of it for rendering.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "sim/sim_types.h"
#include "sim/world_texture.h"

namespace tbv::sim {

struct TextureCacheOptions {
  double level0_texel_m = 0.01;  // finest texel
  int levels = 8;                // 1 cm ... 1.28 m texels
  int tile_texels = 64;          // texels per tile side (+1 apron texel for bilinear)
  // Added to log2(footprint / texel): bilinear reconstruction blurs by about one more texel,
  // so -0.5 makes the overall blur match the analytic box filter of the pixel footprint.
  double lod_bias = -0.5;
  std::size_t max_bytes = std::size_t{768} << 20;  // beyond this, tiles go to per-cursor scratch
};

class TextureCache {
 public:
  struct Tile;

  /// Per-thread lookup memo: the last tile used at each level, plus scratch tiles used when
  /// the budget is exhausted. Create one per task (cheap); never share between threads, and
  /// never keep one across evict_unused_before() (it remembers tile addresses).
  class Cursor {
   public:
    Cursor();
    ~Cursor();
    Cursor(const Cursor&) = delete;
    Cursor& operator=(const Cursor&) = delete;

   private:
    friend class TextureCache;
    static constexpr int kMaxLevels = 16;
    std::array<std::uint64_t, kMaxLevels> key_{};
    std::array<const Tile*, kMaxLevels> tile_{};
    std::array<std::unique_ptr<Tile>, kMaxLevels> scratch_;
  };

  explicit TextureCache(const WorldTexture& texture, TextureCacheOptions options = {});
  ~TextureCache();
  TextureCache(const TextureCache&) = delete;
  TextureCache& operator=(const TextureCache&) = delete;

  /// Pre-filtered colour at city (x, y) for a ground footprint of `footprint_m` metres:
  /// trilinear (bilinear within the two nearest levels).
  Rgb sample(double x, double y, double footprint_m, Cursor& cursor) const;
  /// Same footprint, bilinear within the single level nearest to it (in log2): half the
  /// memory traffic of sample(), what the camera renderer uses. Switching levels as the
  /// footprint crosses 2^(l + 1/2) texels is invisible under sensor noise and JPEG.
  Rgb sample_nearest_level(double x, double y, double footprint_m, Cursor& cursor) const;
  /// Bilinear colour within one level (tests and the level-blend of sample()).
  Rgb sample_level(int level, double x, double y, Cursor& cursor) const;
  /// The stored value of texel (i, j) of `level` (fixed point, 1/64 grey level).
  Rgb texel(int level, std::int64_t i, std::int64_t j, Cursor& cursor) const;

  double texel_m(int level) const { return texel_m_[static_cast<std::size_t>(level)]; }
  int levels() const { return o_.levels; }
  const TextureCacheOptions& options() const { return o_; }

  /// Tiles currently held, their memory, and how many tiles were ever filled (incl. scratch).
  std::size_t tile_count() const { return live_tiles_.load(std::memory_order_relaxed); }
  std::size_t bytes() const { return tile_count() * tile_bytes(); }
  std::size_t tiles_filled() const { return filled_.load(std::memory_order_relaxed); }
  std::size_t tile_bytes() const;

  /// Tiles touched from now on are stamped with `epoch` (not concurrent with sample()).
  void set_epoch(std::uint32_t epoch) { epoch_ = epoch; }
  /// Drops tiles last used before `epoch`; returns how many (not concurrent with sample()).
  std::size_t evict_unused_before(std::uint32_t epoch);

 private:
  const Tile& tile(int level, std::int64_t tx, std::int64_t ty, Cursor& cursor) const;
  const Tile& find_or_fill(int level, std::uint64_t key, std::int64_t tx, std::int64_t ty,
                           Cursor& cursor) const;
  void fill(Tile& t, int level, std::int64_t tx, std::int64_t ty) const;
  std::unique_ptr<Tile> new_tile(std::uint64_t key) const;

  const WorldTexture& texture_;
  TextureCacheOptions o_;
  std::vector<double> texel_m_;
  std::vector<double> inv_texel_m_;
  double lod_scale_ = 1.0;  // footprint -> biased level-0 texels
  int shift_ = 6;           // log2(tile_texels)
  std::size_t max_tiles_ = 0;
  std::uint32_t epoch_ = 0;
  mutable std::vector<std::atomic<Tile*>>
      slots_;  // open addressing, linear probing, never deleted concurrently
  mutable std::atomic<std::size_t> live_tiles_{0};
  mutable std::atomic<std::size_t> filled_{0};
};

}  // namespace tbv::sim
