// Feather V2 (Arrow IPC file) writer, written from the Arrow format specification.
//
// Layout, as pyarrow writes it: "ARROW1\0\0", the Schema message, one RecordBatch message per
// max_batch_rows rows, the end-of-stream marker, the Footer flatbuffer, its int32 length and
// "ARROW1". Metadata flatbuffers are built here by a small serialiser that lays every object out
// front to back (vtable, table, then the table's children), so every offset points forward and
// every scalar is aligned to its size relative to the flatbuffer start, as FlatBuffers verifiers
// require. Body buffers start on 64-byte boundaries. No timestamps or random state go into the
// output, so the same table always gives the same bytes.
#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <cstring>

#include "core/error.h"
#include "core/files.h"
#include "formats/feather.h"

namespace tbv::feather {

namespace {

constexpr std::string_view kFileStart{"ARROW1\0\0", 8};
constexpr std::string_view kMagic = "ARROW1";
constexpr std::size_t kBodyAlignment = 64;
constexpr std::int16_t kMetadataV5 = 4;
constexpr std::int32_t kZstdLevel = 1;
enum : std::uint8_t { kHeaderSchema = 1, kHeaderRecordBatch = 3 };
enum : std::uint8_t { kTagInt = 2, kTagFloatingPoint = 3, kTagUtf8 = 5, kTagBool = 6 };

std::size_t align_up(std::size_t n, std::size_t alignment) {
  return (n + alignment - 1) / alignment * alignment;
}

template <typename T>
void append_le(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}

template <typename T>
void store_le(std::string& out, std::size_t pos, T value) {
  std::memcpy(out.data() + pos, &value, sizeof(T));
}

// ---- a flatbuffer described as a tree, then serialised ---------------------------------------

struct FbObject {
  enum class Kind : std::uint8_t { Table, String, TableVector, StructVector };
  struct Scalar {
    int slot;
    std::uint64_t bits;
    std::size_t size;
  };
  Kind kind = Kind::Table;
  std::vector<Scalar> scalars;  // Table
  std::vector<FbObject> items;  // Table: children; TableVector: elements
  std::vector<int> item_slots;  // Table: the slot of each child
  std::string bytes;            // String: characters; StructVector: the packed structs
  std::size_t count = 0;        // StructVector
  std::size_t struct_alignment = 1;

  template <typename T>
  FbObject& scalar(int slot, T value) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &value, sizeof(T));  // little-endian host: the low bytes are the value
    scalars.push_back({slot, bits, sizeof(T)});
    return *this;
  }
  // FlatBuffers writers leave out scalars equal to the schema default; so does pyarrow.
  template <typename T>
  FbObject& scalar_unless_default(int slot, T value, T fallback) {
    return value == fallback ? *this : scalar(slot, value);
  }
  FbObject& child(int slot, FbObject object) {
    items.push_back(std::move(object));
    item_slots.push_back(slot);
    return *this;
  }
};

FbObject fb_string(std::string_view s) {
  FbObject o;
  o.kind = FbObject::Kind::String;
  o.bytes = std::string(s);
  return o;
}

FbObject fb_tables(std::vector<FbObject> elements) {
  FbObject o;
  o.kind = FbObject::Kind::TableVector;
  o.items = std::move(elements);
  return o;
}

FbObject fb_structs(std::string packed, std::size_t count, std::size_t alignment) {
  FbObject o;
  o.kind = FbObject::Kind::StructVector;
  o.bytes = std::move(packed);
  o.count = count;
  o.struct_alignment = alignment;
  return o;
}

class FbSerializer {
 public:
  std::string finish(const FbObject& root) {
    out_.assign(4, '\0');
    store_le<std::uint32_t>(out_, 0, static_cast<std::uint32_t>(write(root)));
    out_.resize(align_up(out_.size(), 8), '\0');
    return std::move(out_);
  }

 private:
  void pad_to(std::size_t alignment) { out_.resize(align_up(out_.size(), alignment), '\0'); }

  // Patches the uoffset at `at` to point at `target` (always forward).
  void link(std::size_t at, std::size_t target) {
    store_le<std::uint32_t>(out_, at, static_cast<std::uint32_t>(target - at));
  }

  std::size_t write(const FbObject& o) {
    switch (o.kind) {
      case FbObject::Kind::Table: return write_table(o);
      case FbObject::Kind::String: return write_string(o);
      case FbObject::Kind::TableVector: return write_table_vector(o);
      case FbObject::Kind::StructVector: return write_struct_vector(o);
    }
    return 0;
  }

  std::size_t write_table(const FbObject& o) {
    struct Placed {
      int slot;
      std::size_t size;
      std::size_t offset;
      std::size_t index;  // into scalars, or into items (child)
      bool is_child;
    };
    std::vector<Placed> placed;
    for (std::size_t i = 0; i < o.scalars.size(); ++i)
      placed.push_back({o.scalars[i].slot, o.scalars[i].size, 0, i, false});
    for (std::size_t i = 0; i < o.items.size(); ++i) placed.push_back({o.item_slots[i], 4, 0, i, true});
    // Largest first keeps padding small; the table start is aligned to the largest field.
    std::stable_sort(placed.begin(), placed.end(),
                     [](const Placed& a, const Placed& b) { return a.size > b.size; });
    std::size_t inline_size = 4;  // the soffset to the vtable
    std::size_t table_alignment = 4;
    int slots = 0;
    for (auto& p : placed) {
      inline_size = align_up(inline_size, p.size);
      p.offset = inline_size;
      inline_size += p.size;
      table_alignment = std::max(table_alignment, p.size);
      slots = std::max(slots, p.slot + 1);
    }

    pad_to(2);
    const std::size_t vtable = out_.size();
    std::vector<std::uint16_t> entries(static_cast<std::size_t>(slots), 0);
    for (const auto& p : placed)
      entries[static_cast<std::size_t>(p.slot)] = static_cast<std::uint16_t>(p.offset);
    append_le<std::uint16_t>(out_, static_cast<std::uint16_t>(4 + 2 * entries.size()));
    append_le<std::uint16_t>(out_, static_cast<std::uint16_t>(inline_size));
    for (auto e : entries) append_le<std::uint16_t>(out_, e);

    pad_to(table_alignment);
    const std::size_t table = out_.size();
    out_.resize(table + inline_size, '\0');
    store_le<std::int32_t>(out_, table, static_cast<std::int32_t>(table - vtable));
    for (const auto& p : placed)
      if (!p.is_child) std::memcpy(out_.data() + table + p.offset, &o.scalars[p.index].bits, p.size);
    for (const auto& p : placed)
      if (p.is_child) link(table + p.offset, write(o.items[p.index]));
    return table;
  }

  std::size_t write_string(const FbObject& o) {
    pad_to(4);
    const std::size_t pos = out_.size();
    append_le<std::uint32_t>(out_, static_cast<std::uint32_t>(o.bytes.size()));
    out_ += o.bytes;
    out_.push_back('\0');
    return pos;
  }

  std::size_t write_table_vector(const FbObject& o) {
    pad_to(4);
    const std::size_t pos = out_.size();
    append_le<std::uint32_t>(out_, static_cast<std::uint32_t>(o.items.size()));
    out_.resize(pos + 4 + 4 * o.items.size(), '\0');
    for (std::size_t i = 0; i < o.items.size(); ++i) link(pos + 4 + 4 * i, write(o.items[i]));
    return pos;
  }

  std::size_t write_struct_vector(const FbObject& o) {
    // The length word sits just before the first element, which is aligned for the struct.
    const std::size_t alignment = std::max<std::size_t>(o.struct_alignment, 4);
    out_.resize(align_up(out_.size() + 4, alignment) - 4, '\0');
    const std::size_t pos = out_.size();
    append_le<std::uint32_t>(out_, static_cast<std::uint32_t>(o.count));
    out_ += o.bytes;
    return pos;
  }

  std::string out_;
};

// ---- Arrow metadata ---------------------------------------------------------------------------

FbObject arrow_type(Type type, std::uint8_t& tag) {
  FbObject t;
  auto int_type = [&](std::int32_t bits, bool is_signed) {
    tag = kTagInt;
    t.scalar<std::int32_t>(0, bits).scalar_unless_default<std::uint8_t>(1, is_signed ? 1 : 0, 0);
  };
  auto float_type = [&](std::int16_t precision) {
    tag = kTagFloatingPoint;
    t.scalar_unless_default<std::int16_t>(0, precision, 0);
  };
  switch (type) {
    case Type::Int8: int_type(8, true); break;
    case Type::Int16: int_type(16, true); break;
    case Type::Int32: int_type(32, true); break;
    case Type::Int64: int_type(64, true); break;
    case Type::UInt8: int_type(8, false); break;
    case Type::UInt16: int_type(16, false); break;
    case Type::UInt32: int_type(32, false); break;
    case Type::UInt64: int_type(64, false); break;
    case Type::Float16: float_type(0); break;
    case Type::Float32: float_type(1); break;
    case Type::Float64: float_type(2); break;
    case Type::Bool: tag = kTagBool; break;
    case Type::Utf8: tag = kTagUtf8; break;
  }
  return t;
}

FbObject schema_object(const Table& table) {
  std::vector<FbObject> fields;
  for (const auto& column : table.columns()) {
    std::uint8_t tag = 0;
    FbObject type = arrow_type(column.type(), tag);
    FbObject field;
    field.child(0, fb_string(column.name()))
        .scalar<std::uint8_t>(1, 1)  // nullable, as pandas-made tables declare
        .scalar<std::uint8_t>(2, tag)
        .child(3, std::move(type))
        .child(5, fb_tables({}));  // no children; Arrow readers expect the vector
    fields.push_back(std::move(field));
  }
  FbObject schema;
  schema.child(1, fb_tables(std::move(fields)));
  if (!table.metadata().empty()) {
    std::vector<FbObject> pairs;
    for (const auto& [key, value] : table.metadata()) {
      FbObject kv;
      kv.child(0, fb_string(key)).child(1, fb_string(value));
      pairs.push_back(std::move(kv));
    }
    schema.child(2, fb_tables(std::move(pairs)));
  }
  return schema;
}

// A message flatbuffer with its continuation word and length; the length includes the padding.
std::string encapsulate(const std::string& flatbuffer) {
  std::string out;
  append_le<std::uint32_t>(out, 0xFFFFFFFFu);
  append_le<std::int32_t>(out, static_cast<std::int32_t>(flatbuffer.size()));
  out += flatbuffer;
  return out;
}

std::string message(std::uint8_t header_type, FbObject header, std::int64_t body_length) {
  FbObject m;
  m.scalar<std::int16_t>(0, kMetadataV5)
      .scalar<std::uint8_t>(1, header_type)
      .child(2, std::move(header))
      .scalar_unless_default<std::int64_t>(3, body_length, 0);
  return encapsulate(FbSerializer().finish(m));
}

}  // namespace

// ---- record batches ---------------------------------------------------------------------------

class TableWriterImpl {
 public:
  TableWriterImpl(const Table& table, const WriteOptions& options) : table_(table), options_(options) {}

  std::string write();

 private:
  std::string record_batch(std::size_t row0, std::size_t rows);
  void add_column(const Column& column, std::size_t row0, std::size_t rows);
  void add_buffer(std::span<const std::uint8_t> raw);
  void add_buffer(const std::vector<std::uint8_t>& raw) { add_buffer(std::span<const std::uint8_t>(raw)); }
  std::string compress(std::span<const std::uint8_t> raw) const;

  const Table& table_;
  const WriteOptions& options_;
  // The batch being built.
  std::string body_;
  std::string nodes_;
  std::string buffers_;
  std::size_t node_count_ = 0;
  std::size_t buffer_count_ = 0;
};

std::string TableWriterImpl::write() {
  TBV_CHECK(options_.max_batch_rows > 0, table_.source(), "max_batch_rows must be positive");
  std::string out(kFileStart);
  out += message(kHeaderSchema, schema_object(table_), 0);
  std::string blocks;
  std::size_t block_count = 0;
  for (std::size_t row0 = 0; row0 < table_.num_rows(); row0 += options_.max_batch_rows) {
    const std::size_t rows = std::min(options_.max_batch_rows, table_.num_rows() - row0);
    const std::string meta = record_batch(row0, rows);
    append_le<std::int64_t>(blocks, static_cast<std::int64_t>(out.size()));
    append_le<std::int32_t>(blocks, static_cast<std::int32_t>(meta.size()));
    append_le<std::int32_t>(blocks, 0);  // struct padding
    append_le<std::int64_t>(blocks, static_cast<std::int64_t>(body_.size()));
    ++block_count;
    out += meta;
    out += body_;
  }
  append_le<std::uint32_t>(out, 0xFFFFFFFFu);  // end of stream
  append_le<std::int32_t>(out, 0);

  FbObject footer;
  footer.scalar<std::int16_t>(0, kMetadataV5)
      .child(1, schema_object(table_))
      .child(2, fb_structs({}, 0, 8))
      .child(3, fb_structs(std::move(blocks), block_count, 8));
  const std::string footer_bytes = FbSerializer().finish(footer);
  out += footer_bytes;
  append_le<std::int32_t>(out, static_cast<std::int32_t>(footer_bytes.size()));
  out += kMagic;
  return out;
}

std::string TableWriterImpl::record_batch(std::size_t row0, std::size_t rows) {
  body_.clear();
  nodes_.clear();
  buffers_.clear();
  node_count_ = buffer_count_ = 0;
  for (const auto& column : table_.columns()) add_column(column, row0, rows);

  FbObject batch;
  batch.scalar<std::int64_t>(0, static_cast<std::int64_t>(rows))
      .child(1, fb_structs(nodes_, node_count_, 8))
      .child(2, fb_structs(buffers_, buffer_count_, 8));
  if (options_.compression != Compression::None) {
    FbObject compression;
    compression.scalar_unless_default<std::int8_t>(0, options_.compression == Compression::Zstd ? 1 : 0, 0);
    batch.child(3, std::move(compression));
  }
  return message(kHeaderRecordBatch, std::move(batch), static_cast<std::int64_t>(body_.size()));
}

namespace {
// Packs one bit per row (LSB first) from a predicate over rows [row0, row0 + rows).
template <typename Bit>
std::vector<std::uint8_t> pack_bits(std::size_t row0, std::size_t rows, Bit bit) {
  std::vector<std::uint8_t> bits((rows + 7) / 8, 0);
  for (std::size_t i = 0; i < rows; ++i)
    if (bit(row0 + i)) bits[i >> 3] = static_cast<std::uint8_t>(bits[i >> 3] | (1u << (i & 7)));
  return bits;
}
}  // namespace

void TableWriterImpl::add_column(const Column& column, std::size_t row0, std::size_t rows) {
  std::size_t nulls = 0;
  if (!column.validity_.empty())
    nulls = static_cast<std::size_t>(
        std::count(column.validity_.begin() + static_cast<std::ptrdiff_t>(row0),
                   column.validity_.begin() + static_cast<std::ptrdiff_t>(row0 + rows), false));
  append_le<std::int64_t>(nodes_, static_cast<std::int64_t>(rows));
  append_le<std::int64_t>(nodes_, static_cast<std::int64_t>(nulls));
  ++node_count_;
  if (nulls > 0)
    add_buffer(pack_bits(row0, rows, [&](std::size_t r) { return bool(column.validity_[r]); }));
  else
    add_buffer(std::span<const std::uint8_t>());

  if (column.type_ == Type::Utf8) {
    const std::int32_t base = column.offsets_[row0];
    std::vector<std::uint8_t> offsets((rows + 1) * 4);
    for (std::size_t i = 0; i <= rows; ++i) {
      const std::int32_t rebased = column.offsets_[row0 + i] - base;
      std::memcpy(offsets.data() + 4 * i, &rebased, 4);
    }
    add_buffer(offsets);
    const auto chars = std::span<const std::uint8_t>(column.data_)
                           .subspan(static_cast<std::size_t>(base),
                                    static_cast<std::size_t>(column.offsets_[row0 + rows] - base));
    add_buffer(chars);
  } else if (column.type_ == Type::Bool) {
    add_buffer(pack_bits(row0, rows, [&](std::size_t r) { return column.data_[r] != 0; }));
  } else {
    const std::size_t width = type_width(column.type_);
    add_buffer(std::span<const std::uint8_t>(column.data_).subspan(row0 * width, rows * width));
  }
}

void TableWriterImpl::add_buffer(std::span<const std::uint8_t> raw) {
  const std::size_t offset = body_.size();
  if (!raw.empty()) {
    if (options_.compression == Compression::None) {
      body_.append(reinterpret_cast<const char*>(raw.data()), raw.size());
    } else {
      append_le<std::int64_t>(body_, static_cast<std::int64_t>(raw.size()));  // uncompressed length
      body_ += compress(raw);
    }
  }
  append_le<std::int64_t>(buffers_, static_cast<std::int64_t>(offset));
  append_le<std::int64_t>(buffers_, static_cast<std::int64_t>(body_.size() - offset));
  ++buffer_count_;
  body_.resize(align_up(body_.size(), kBodyAlignment), '\0');
}

std::string TableWriterImpl::compress(std::span<const std::uint8_t> raw) const {
  std::string out;
  if (options_.compression == Compression::Lz4Frame) {
    // Default preferences: 64 KiB linked blocks, no checksums, no content size (as pyarrow).
    out.resize(LZ4F_compressFrameBound(raw.size(), nullptr));
    const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), raw.data(), raw.size(), nullptr);
    TBV_CHECK(!LZ4F_isError(n), table_.source(), "LZ4 compression failed: {}", LZ4F_getErrorName(n));
    out.resize(n);
  } else {
    out.resize(ZSTD_compressBound(raw.size()));
    const std::size_t n = ZSTD_compress(out.data(), out.size(), raw.data(), raw.size(), kZstdLevel);
    TBV_CHECK(!ZSTD_isError(n), table_.source(), "zstd compression failed: {}", ZSTD_getErrorName(n));
    out.resize(n);
  }
  return out;
}

std::string write_bytes(const Table& table, const WriteOptions& options) {
  return TableWriterImpl(table, options).write();
}

void write_file(const Table& table, const std::filesystem::path& path, const WriteOptions& options) {
  tbv::write_file_atomic(path, write_bytes(table, options));
}

}  // namespace tbv::feather
