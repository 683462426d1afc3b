#include "sim/texture_cache.h"

#include <algorithm>
#include <bit>
#include <cmath>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "core/error.h"

namespace tbv::sim {

namespace {

constexpr float kFixedScale = 64.0f;  // texels are stored as uint16 in 1/64 grey levels
constexpr std::size_t kChannels = 4;  // RGB + pad: one 8-byte load per texel
constexpr std::int64_t kCoordOffset = std::int64_t{1} << 29;  // tile indices are biased into 30 bits

std::uint64_t tile_key(int level, std::int64_t tx, std::int64_t ty) {
  return static_cast<std::uint64_t>(level) | (static_cast<std::uint64_t>(tx + kCoordOffset) << 4) |
         (static_cast<std::uint64_t>(ty + kCoordOffset) << 34);
}

}  // namespace

struct TextureCache::Tile {
  std::uint64_t key = 0;
  std::atomic<int> ready{0};                 // 0 while its filler works, then 1
  std::atomic<std::uint32_t> last_epoch{0};  // for evict_unused_before
  std::vector<std::uint16_t> rgb;            // (T + 1)^2 texels, row-major by y, RGB + 1 pad
};

TextureCache::Cursor::Cursor() {
  key_.fill(~std::uint64_t{0});
}
TextureCache::Cursor::~Cursor() = default;

TextureCache::TextureCache(const WorldTexture& texture, TextureCacheOptions options)
    : texture_(texture), o_(options) {
  TBV_CHECK(o_.levels >= 1 && o_.levels <= Cursor::kMaxLevels, "TextureCache", "levels {} not in 1..{}",
            o_.levels, Cursor::kMaxLevels);
  TBV_CHECK(o_.tile_texels >= 4 && o_.tile_texels <= 1024 &&
                std::has_single_bit(static_cast<unsigned>(o_.tile_texels)),
            "TextureCache", "tile_texels {} must be a power of two in 4..1024", o_.tile_texels);
  TBV_CHECK(o_.level0_texel_m > 0, "TextureCache", "level0_texel_m must be positive");
  for (int l = 0; l < o_.levels; ++l) {
    texel_m_.push_back(std::ldexp(o_.level0_texel_m, l));
    inv_texel_m_.push_back(1.0 / texel_m_.back());
  }
  lod_scale_ = inv_texel_m_[0] * std::exp2(o_.lod_bias);
  shift_ = std::countr_zero(static_cast<unsigned>(o_.tile_texels));
  max_tiles_ = std::max<std::size_t>(1, o_.max_bytes / tile_bytes());
  // At most half full, so linear probing stays short and always finds a free slot.
  slots_ = std::vector<std::atomic<Tile*>>(std::bit_ceil(2 * max_tiles_ + 1));
}

TextureCache::~TextureCache() {
  for (auto& s : slots_) delete s.load(std::memory_order_relaxed);
}

std::size_t TextureCache::tile_bytes() const {
  const auto n = static_cast<std::size_t>(o_.tile_texels + 1);
  return sizeof(Tile) + n * n * kChannels * sizeof(std::uint16_t);
}

std::unique_ptr<TextureCache::Tile> TextureCache::new_tile(std::uint64_t key) const {
  auto t = std::make_unique<Tile>();
  t->key = key;
  const auto n = static_cast<std::size_t>(o_.tile_texels + 1);
  t->rgb.resize(n * n * kChannels);
  return t;
}

void TextureCache::fill(Tile& t, int level, std::int64_t tx, std::int64_t ty) const {
  const int T = o_.tile_texels;
  const double s = texel_m(level);
  std::uint16_t* out = t.rgb.data();
  for (int j = 0; j <= T; ++j) {
    const double y = (static_cast<double>(ty * T + j) + 0.5) * s;
    for (int i = 0; i <= T; ++i, out += kChannels) {
      const double x = (static_cast<double>(tx * T + i) + 0.5) * s;
      const Rgb c = texture_.color_at(x, y, s);
      for (int ch = 0; ch < 3; ++ch)
        out[ch] = static_cast<std::uint16_t>(std::lround(std::clamp(c[ch] * kFixedScale, 0.0f, 65535.0f)));
      out[3] = 0;
    }
  }
  filled_.fetch_add(1, std::memory_order_relaxed);
}

const TextureCache::Tile& TextureCache::find_or_fill(int level, std::uint64_t key, std::int64_t tx,
                                                     std::int64_t ty, Cursor& cursor) const {
  const std::size_t mask = slots_.size() - 1;
  std::unique_ptr<Tile> mine;
  auto& slots = slots_;
  for (std::size_t i = mix64(key) & mask, probes = 0; probes < slots.size(); ++probes, i = (i + 1) & mask) {
    Tile* t = slots[i].load(std::memory_order_acquire);
    if (!t) {
      if (!mine) {
        if (live_tiles_.fetch_add(1, std::memory_order_relaxed) >= max_tiles_) {
          live_tiles_.fetch_sub(1, std::memory_order_relaxed);
          break;
        }
        mine = new_tile(key);
      }
      Tile* expected = nullptr;
      if (slots[i].compare_exchange_strong(expected, mine.get(), std::memory_order_acq_rel,
                                           std::memory_order_acquire)) {
        Tile* won = mine.release();
        fill(*won, level, tx, ty);
        won->last_epoch.store(epoch_, std::memory_order_relaxed);
        won->ready.store(1, std::memory_order_release);
        won->ready.notify_all();
        return *won;
      }
      t = expected;  // another thread took this slot first: examine its tile
    }
    if (t->key == key) {
      if (mine) {
        mine.reset();
        live_tiles_.fetch_sub(1, std::memory_order_relaxed);
      }
      while (t->ready.load(std::memory_order_acquire) == 0) t->ready.wait(0, std::memory_order_acquire);
      if (t->last_epoch.load(std::memory_order_relaxed) != epoch_)
        t->last_epoch.store(epoch_, std::memory_order_relaxed);
      return *t;
    }
  }
  if (mine) live_tiles_.fetch_sub(1, std::memory_order_relaxed);
  // Over budget: compute the tile privately. Same coordinates, same values, so the image is
  // identical; it only costs time.
  auto& scratch = cursor.scratch_[static_cast<std::size_t>(level)];
  if (!scratch) scratch = new_tile(key);
  scratch->key = key;
  fill(*scratch, level, tx, ty);
  return *scratch;
}

const TextureCache::Tile& TextureCache::tile(int level, std::int64_t tx, std::int64_t ty,
                                             Cursor& cursor) const {
  const std::uint64_t key = tile_key(level, tx, ty);
  const auto l = static_cast<std::size_t>(level);
  if (cursor.key_[l] == key && cursor.tile_[l]) return *cursor.tile_[l];
  const Tile& t = find_or_fill(level, key, tx, ty, cursor);
  cursor.key_[l] = key;
  cursor.tile_[l] = &t;
  return t;
}

Rgb TextureCache::texel(int level, std::int64_t i, std::int64_t j, Cursor& cursor) const {
  const int shift = shift_;
  const std::int64_t tx = i >> shift, ty = j >> shift;  // arithmetic shift = floor division
  const Tile& t = tile(level, tx, ty, cursor);
  const auto li = static_cast<std::size_t>(i - (tx << shift)),
             lj = static_cast<std::size_t>(j - (ty << shift));
  const std::uint16_t* p =
      t.rgb.data() + kChannels * (lj * static_cast<std::size_t>(o_.tile_texels + 1) + li);
  return Rgb(p[0], p[1], p[2]) * (1.0f / kFixedScale);
}

Rgb TextureCache::sample_level(int level, double x, double y, Cursor& cursor) const {
  const double inv = inv_texel_m_[static_cast<std::size_t>(level)];
  const double u = x * inv - 0.5, v = y * inv - 0.5;  // texel centres at integer (u, v)
  const double fu = std::floor(u), fv = std::floor(v);
  const auto i = static_cast<std::int64_t>(fu), j = static_cast<std::int64_t>(fv);
  const auto a = static_cast<float>(u - fu), b = static_cast<float>(v - fv);
  const int shift = shift_;
  const std::int64_t tx = i >> shift, ty = j >> shift;
  const Tile& t = tile(level, tx, ty, cursor);
  // The apron column/row (index T) holds the next tile's first texels, so (i + 1, j + 1)
  // always lies in the same tile.
  const auto stride = static_cast<std::size_t>(o_.tile_texels + 1) * kChannels;
  const std::uint16_t* p = t.rgb.data() + static_cast<std::size_t>(j - (ty << shift)) * stride +
                           kChannels * static_cast<std::size_t>(i - (tx << shift));
  const std::uint16_t* q = p + stride;
#if defined(__SSE2__)
  // All four channels at once (the same arithmetic per channel as the scalar path).
  const __m128i zero = _mm_setzero_si128();
  auto load = [&](const std::uint16_t* texel) {
    return _mm_cvtepi32_ps(
        _mm_unpacklo_epi16(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(texel)), zero));
  };
  const __m128 va = _mm_set1_ps(a), vb = _mm_set1_ps(b);
  const __m128 p0 = load(p), p1 = load(p + kChannels), q0 = load(q), q1 = load(q + kChannels);
  const __m128 top = _mm_add_ps(p0, _mm_mul_ps(_mm_sub_ps(p1, p0), va));
  const __m128 bottom = _mm_add_ps(q0, _mm_mul_ps(_mm_sub_ps(q1, q0), va));
  alignas(16) float out[4];
  _mm_store_ps(out, _mm_mul_ps(_mm_add_ps(top, _mm_mul_ps(_mm_sub_ps(bottom, top), vb)),
                               _mm_set1_ps(1.0f / kFixedScale)));
  return Rgb(out[0], out[1], out[2]);
#else
  Rgb c;
  for (int ch = 0; ch < 3; ++ch) {
    const float top = p[ch] + (static_cast<float>(p[kChannels + ch]) - p[ch]) * a;
    const float bottom = q[ch] + (static_cast<float>(q[kChannels + ch]) - q[ch]) * a;
    c[ch] = (top + (bottom - top) * b) * (1.0f / kFixedScale);
  }
  return c;
#endif
}

Rgb TextureCache::sample(double x, double y, double footprint_m, Cursor& cursor) const {
  // Level of detail from the binary exponent of the biased footprint in level-0 texels; the
  // blend weight is linear in the footprint within the octave (0 at 2^l, 1 at 2^(l+1)), which
  // is continuous across octaves and needs no log2.
  const double scaled = footprint_m * lod_scale_;
  if (!(scaled > 1.0)) return sample_level(0, x, y, cursor);
  const auto bits = std::bit_cast<std::uint64_t>(scaled);
  const int l = static_cast<int>((bits >> 52) & 0x7FF) - 1023;  // scaled in [2^l, 2^(l+1))
  const int top = o_.levels - 1;
  if (l >= top) return sample_level(top, x, y, cursor);
  const auto w =
      static_cast<float>(std::bit_cast<double>((bits & 0x000FFFFFFFFFFFFFull) | 0x3FF0000000000000ull) - 1.0);
  const Rgb fine = sample_level(l, x, y, cursor);
  const Rgb coarse = sample_level(l + 1, x, y, cursor);
  return fine + (coarse - fine) * w;
}

Rgb TextureCache::sample_nearest_level(double x, double y, double footprint_m, Cursor& cursor) const {
  // Level = floor(log2(scaled) + 1/2), read off the binary exponent of scaled * sqrt(2).
  const double scaled = footprint_m * lod_scale_ * 1.4142135623730951;
  if (!(scaled >= 2.0)) return sample_level(0, x, y, cursor);
  const int l = static_cast<int>((std::bit_cast<std::uint64_t>(scaled) >> 52) & 0x7FF) - 1023;
  return sample_level(std::min(l, o_.levels - 1), x, y, cursor);
}

std::size_t TextureCache::evict_unused_before(std::uint32_t epoch) {
  std::vector<Tile*> keep;
  std::size_t dropped = 0;
  for (auto& s : slots_) {
    Tile* t = s.exchange(nullptr, std::memory_order_relaxed);
    if (!t) continue;
    if (t->last_epoch.load(std::memory_order_relaxed) >= epoch) {
      keep.push_back(t);
    } else {
      delete t;
      ++dropped;
    }
  }
  const std::size_t mask = slots_.size() - 1;
  for (Tile* t : keep) {
    std::size_t i = mix64(t->key) & mask;
    while (slots_[i].load(std::memory_order_relaxed)) i = (i + 1) & mask;
    slots_[i].store(t, std::memory_order_relaxed);
  }
  live_tiles_.store(keep.size(), std::memory_order_relaxed);
  return dropped;
}

}  // namespace tbv::sim
