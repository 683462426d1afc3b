// Feather V2 (Arrow IPC file) reader, written from the Arrow format specification
// (File.fbs, Message.fbs, Schema.fbs and the IPC chapter of the columnar format).
//
// The input is untrusted. Metadata is decoded from FlatBuffers by hand, with every offset checked
// against the buffer it points into; every body buffer is checked against the message body; every
// decompressed size is bounded before anything is allocated. Reading happens in two passes: the
// first validates all record batches and sizes, the second decodes straight into each column's
// contiguous storage.
#include <lz4frame.h>
#include <zstd.h>

#include <array>
#include <cstring>
#include <memory>

#include "core/error.h"
#include "core/files.h"
#include "formats/feather.h"

namespace tbv::feather {

namespace {

constexpr std::string_view kMagic = "ARROW1";
constexpr std::uint32_t kContinuation = 0xFFFFFFFFu;
// Keeps every size computation (rows * 8, rows + 1, ...) far away from overflow.
constexpr std::uint64_t kMaxRows = std::uint64_t{1} << 40;
// MetadataVersion values accepted: V4 (3) and V5 (4).
constexpr std::int16_t kMinMetadataVersion = 3;
constexpr std::int16_t kMaxMetadataVersion = 4;

// Arrow Type union tags (Schema.fbs), named in errors about unsupported columns.
constexpr std::array<std::string_view, 27> kTypeTagNames = {
    "NONE",          "Null",      "Int",           "FloatingPoint",
    "Binary",        "Utf8",      "Bool",          "Decimal",
    "Date",          "Time",      "Timestamp",     "Interval",
    "List",          "Struct_",   "Union",         "FixedSizeBinary",
    "FixedSizeList", "Map",       "Duration",      "LargeBinary",
    "LargeUtf8",     "LargeList", "RunEndEncoded", "BinaryView",
    "Utf8View",      "ListView",  "LargeListView"};
enum TypeTag : std::uint8_t { kTagInt = 2, kTagFloatingPoint = 3, kTagUtf8 = 5, kTagBool = 6 };
enum HeaderTag : std::uint8_t { kHeaderRecordBatch = 3 };
enum CodecTag : std::int8_t { kCodecLz4Frame = 0, kCodecZstd = 1 };

template <typename T>
T load_le(const std::uint8_t* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  return value;
}

// ---- FlatBuffers, just enough and bounds-checked --------------------------------------------

class FlatBuffer;

// A vector inside a flatbuffer: `count` elements starting at byte `data`.
struct FlatVector {
  std::size_t data = 0;
  std::size_t count = 0;
};

class FlatTable {
 public:
  FlatTable(const FlatBuffer& buf, std::size_t pos);

  template <typename T>
  T scalar(int slot, T fallback) const;
  std::optional<FlatTable> table(int slot) const;
  /// A vector of inline elements of `element_size` bytes (structs, scalars, or 4-byte offsets).
  /// An absent vector is empty.
  FlatVector vector(int slot, std::size_t element_size) const;
  std::optional<std::string_view> string(int slot) const;
  /// Element i of a vector of tables.
  FlatTable table_element(const FlatVector& vector, std::size_t i) const;

 private:
  std::size_t field(int slot, std::size_t width) const;  // absolute position, 0 when absent
  const FlatBuffer* buf_;
  std::size_t pos_ = 0;
  std::size_t vtable_ = 0;
  std::size_t vtable_size_ = 0;
  std::size_t inline_size_ = 0;
};

class FlatBuffer {
 public:
  FlatBuffer(std::span<const std::uint8_t> bytes, const std::string& where, std::string_view what)
      : bytes_(bytes), where_(where), what_(what) {}

  std::size_t size() const { return bytes_.size(); }
  const std::uint8_t* data() const { return bytes_.data(); }

  /// Fails unless [pos, pos + length) lies inside the buffer.
  void need(std::size_t pos, std::size_t length, std::string_view item) const {
    if (pos > bytes_.size() || length > bytes_.size() - pos)
      corrupt(fmt::format("{} at {} (+{} bytes) lies outside the {}-byte buffer", item, pos, length,
                          bytes_.size()));
  }
  template <typename T>
  T read(std::size_t pos, std::string_view item) const {
    need(pos, sizeof(T), item);
    return load_le<T>(bytes_.data() + pos);
  }
  /// Follows the uoffset stored at `pos` to the object it points to.
  std::size_t deref(std::size_t pos, std::string_view item) const {
    const auto offset = read<std::uint32_t>(pos, item);
    if (offset == 0) corrupt(fmt::format("{} at {} points to itself", item, pos));
    const std::size_t target = pos + offset;
    need(target, 4, item);
    return target;
  }
  FlatTable root() const { return FlatTable(*this, deref(0, "root offset")); }

  [[noreturn]] void corrupt(const std::string& detail) const {
    fail(where_, "corrupt {}: {}", what_, detail);
  }

 private:
  std::span<const std::uint8_t> bytes_;
  const std::string& where_;
  std::string_view what_;
};

FlatTable::FlatTable(const FlatBuffer& buf, std::size_t pos) : buf_(&buf), pos_(pos) {
  const auto to_vtable = buf.read<std::int32_t>(pos, "table");
  const auto vtable = static_cast<std::int64_t>(pos) - to_vtable;
  if (vtable < 0 || static_cast<std::uint64_t>(vtable) > buf.size())
    buf.corrupt(fmt::format("table at {} has its vtable outside the buffer", pos));
  vtable_ = static_cast<std::size_t>(vtable);
  vtable_size_ = buf.read<std::uint16_t>(vtable_, "vtable");
  inline_size_ = buf.read<std::uint16_t>(vtable_ + 2, "vtable");
  if (vtable_size_ < 4 || vtable_size_ % 2 != 0)
    buf.corrupt(fmt::format("vtable at {} has size {}", vtable_, vtable_size_));
  if (inline_size_ < 4) buf.corrupt(fmt::format("table at {} has inline size {}", pos, inline_size_));
  buf.need(vtable_, vtable_size_, "vtable");
  buf.need(pos_, inline_size_, "table");
}

std::size_t FlatTable::field(int slot, std::size_t width) const {
  const std::size_t entry = 4 + 2 * static_cast<std::size_t>(slot);
  if (entry + 2 > vtable_size_) return 0;  // slot beyond the vtable: absent
  const auto offset = load_le<std::uint16_t>(buf_->data() + vtable_ + entry);
  if (offset == 0) return 0;
  if (offset < 4 || offset + width > inline_size_)
    buf_->corrupt(fmt::format("field {} of the table at {} lies outside the table", slot, pos_));
  return pos_ + offset;
}

template <typename T>
T FlatTable::scalar(int slot, T fallback) const {
  const std::size_t pos = field(slot, sizeof(T));
  return pos == 0 ? fallback : load_le<T>(buf_->data() + pos);
}

std::optional<FlatTable> FlatTable::table(int slot) const {
  const std::size_t pos = field(slot, 4);
  if (pos == 0) return std::nullopt;
  return FlatTable(*buf_, buf_->deref(pos, "table offset"));
}

FlatVector FlatTable::vector(int slot, std::size_t element_size) const {
  const std::size_t pos = field(slot, 4);
  if (pos == 0) return {};
  const std::size_t start = buf_->deref(pos, "vector offset");
  const std::size_t count = buf_->read<std::uint32_t>(start, "vector length");
  buf_->need(start + 4, count * element_size, "vector");
  return {start + 4, count};
}

std::optional<std::string_view> FlatTable::string(int slot) const {
  const FlatVector v = vector(slot, 1);
  if (v.data == 0) return std::nullopt;
  return std::string_view(reinterpret_cast<const char*>(buf_->data()) + v.data, v.count);
}

FlatTable FlatTable::table_element(const FlatVector& vector, std::size_t i) const {
  return FlatTable(*buf_, buf_->deref(vector.data + 4 * i, "vector element"));
}

// ---- body buffers ---------------------------------------------------------------------------

enum class Storage : std::uint8_t { Raw, Lz4Frame, Zstd };

// One body buffer as stored, with its decoded size already validated.
struct StoredBuffer {
  const std::uint8_t* payload = nullptr;
  std::size_t payload_size = 0;
  std::size_t decoded_size = 0;
  Storage storage = Storage::Raw;
};

// Largest output a frame of `payload` bytes can produce. An LZ4 sequence yields at most 255
// bytes per input byte; a zstd RLE block yields at most 128 KiB from 4 bytes.
std::size_t max_decoded_size(Storage storage, std::size_t payload) {
  switch (storage) {
    case Storage::Raw: return payload;
    case Storage::Lz4Frame: return payload * 256 + 65536;
    case Storage::Zstd: return payload * 32768 + 131072;
  }
  return 0;
}

// The columns of one record batch, validated, ready to decode.
struct FieldPlan {
  std::size_t null_count = 0;
  StoredBuffer validity;
  StoredBuffer values;  // fixed-width values, bool bits, or utf8 offsets
  StoredBuffer chars;   // utf8 characters
};

struct BatchPlan {
  std::size_t rows = 0;
  std::vector<FieldPlan> fields;
};

struct FieldInfo {
  std::string name;
  Type type = Type::Int64;
};

struct Lz4Deleter {
  void operator()(LZ4F_dctx* ctx) const { LZ4F_freeDecompressionContext(ctx); }
};
struct ZstdDeleter {
  void operator()(ZSTD_DCtx* ctx) const { ZSTD_freeDCtx(ctx); }
};

std::size_t bitmap_bytes(std::size_t rows) {
  return (rows + 7) / 8;
}

bool bit_at(const std::uint8_t* bits, std::size_t i) {
  return (bits[i >> 3] >> (i & 7)) & 1u;
}

}  // namespace

// ---- the reader -----------------------------------------------------------------------------

class TableReaderImpl {
 public:
  TableReaderImpl(std::string_view bytes, const std::string& where)
      : bytes_(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), where_(where) {}

  Table read();

 private:
  struct Block {
    std::int64_t offset;
    std::int32_t metadata_length;
    std::int64_t body_length;
  };

  std::size_t footer_start() const;
  void read_schema(const FlatTable& schema, Table& table);
  FieldInfo read_field(const FlatTable& field) const;
  BatchPlan plan_batch(const Block& block, std::size_t index) const;
  StoredBuffer stored_buffer(std::span<const std::uint8_t> body, const FlatBuffer& meta,
                             const FlatVector& buffers, std::size_t index, std::optional<Storage> codec,
                             const std::string& what) const;
  void check_field_sizes(const FieldPlan& plan, Type type, std::size_t rows, const std::string& what) const;
  void decode_batch(const BatchPlan& batch, std::size_t row0, std::size_t index, Table& table);
  void decode_validity(const FieldPlan& plan, std::size_t row0, std::size_t rows, Column& column,
                       const std::string& what);
  void decode_utf8(const FieldPlan& plan, std::size_t rows, Column& column, const std::string& what);
  // Writes exactly `needed` decoded bytes of `buffer` to `dst`.
  void decode(const StoredBuffer& buffer, std::uint8_t* dst, std::size_t needed, const std::string& what);
  void decompress_lz4(const StoredBuffer& buffer, std::uint8_t* dst, const std::string& what);
  void decompress_zstd(const StoredBuffer& buffer, std::uint8_t* dst, const std::string& what);

  std::span<const std::uint8_t> bytes_;
  const std::string& where_;
  std::size_t footer_pos_ = 0;  // where the footer flatbuffer starts; messages lie before it
  std::vector<FieldInfo> fields_;
  // Decompression contexts, created on first use and reused for every buffer of the file.
  std::unique_ptr<LZ4F_dctx, Lz4Deleter> lz4_;
  std::unique_ptr<ZSTD_DCtx, ZstdDeleter> zstd_;
  std::vector<std::uint8_t> scratch_;
};

std::size_t TableReaderImpl::footer_start() const {
  const std::size_t size = bytes_.size();
  TBV_CHECK(size >= 8 + 10, where_, "not a Feather V2 file: only {} bytes", size);
  TBV_CHECK(std::memcmp(bytes_.data(), kMagic.data(), kMagic.size()) == 0, where_,
            "not a Feather V2 file: no ARROW1 magic at the start");
  TBV_CHECK(std::memcmp(bytes_.data() + size - 6, kMagic.data(), kMagic.size()) == 0, where_,
            "not a Feather V2 file (or truncated): no ARROW1 magic at the end");
  const auto length = load_le<std::int32_t>(bytes_.data() + size - 10);
  TBV_CHECK(length > 0 && static_cast<std::size_t>(length) <= size - 18, where_,
            "corrupt footer: length {} does not fit a {}-byte file", length, size);
  return size - 10 - static_cast<std::size_t>(length);
}

Table TableReaderImpl::read() {
  footer_pos_ = footer_start();
  const FlatBuffer footer(bytes_.subspan(footer_pos_, bytes_.size() - 10 - footer_pos_), where_, "footer");
  const FlatTable root = footer.root();
  const auto version = root.scalar<std::int16_t>(0, 0);
  TBV_CHECK(version >= kMinMetadataVersion && version <= kMaxMetadataVersion, where_,
            "unsupported Arrow metadata version {} (V4 and V5 are supported)", version + 1);
  const auto schema = root.table(1);
  TBV_CHECK(schema.has_value(), where_, "corrupt footer: no schema");
  TBV_CHECK(root.vector(2, 24).count == 0, where_, "dictionary-encoded columns are not supported");

  Table table;
  table.source_ = where_;
  read_schema(*schema, table);

  // Pass 1: validate every batch and every buffer size.
  const FlatVector blocks = root.vector(3, 24);
  std::vector<BatchPlan> batches;
  batches.reserve(blocks.count);
  std::uint64_t total_rows = 0;
  for (std::size_t i = 0; i < blocks.count; ++i) {
    const std::uint8_t* b = footer.data() + blocks.data + 24 * i;
    const Block block{load_le<std::int64_t>(b), load_le<std::int32_t>(b + 8), load_le<std::int64_t>(b + 16)};
    batches.push_back(plan_batch(block, i));
    total_rows += batches.back().rows;
    TBV_CHECK(total_rows <= kMaxRows, where_, "corrupt file: {} rows in all", total_rows);
  }

  // Pass 2: decode into contiguous storage.
  for (auto& column : table.columns_) {
    column.rows_ = total_rows;
    if (column.type_ == Type::Utf8)
      column.offsets_.reserve(total_rows + 1);
    else
      column.data_.resize(total_rows * type_width(column.type_));
  }
  std::size_t row0 = 0;
  for (std::size_t i = 0; i < batches.size(); ++i) {
    decode_batch(batches[i], row0, i, table);
    row0 += batches[i].rows;
  }
  for (auto& column : table.columns_)
    if (!column.validity_.empty()) column.validity_.resize(total_rows, true);
  table.rows_ = total_rows;
  table.batches_ = batches.size();
  return table;
}

void TableReaderImpl::read_schema(const FlatTable& schema, Table& table) {
  TBV_CHECK(schema.scalar<std::int16_t>(0, 0) == 0, where_, "big-endian Arrow files are not supported");
  const FlatVector fields = schema.vector(1, 4);
  for (std::size_t i = 0; i < fields.count; ++i) {
    fields_.push_back(read_field(schema.table_element(fields, i)));
    Column column(fields_.back().name, fields_.back().type);
    column.source_ = where_;
    if (column.type_ == Type::Utf8) column.offsets_.push_back(0);
    table.columns_.push_back(std::move(column));
  }
  const FlatVector metadata = schema.vector(2, 4);
  for (std::size_t i = 0; i < metadata.count; ++i) {
    const FlatTable kv = schema.table_element(metadata, i);
    table.metadata_.emplace_back(std::string(kv.string(0).value_or("")),
                                 std::string(kv.string(1).value_or("")));
  }
}

FieldInfo TableReaderImpl::read_field(const FlatTable& field) const {
  FieldInfo info{std::string(field.string(0).value_or("")), Type::Int64};
  const auto tag = field.scalar<std::uint8_t>(2, 0);
  const auto type = field.table(3);
  TBV_CHECK(!field.table(4).has_value(), where_, "column '{}' is dictionary-encoded (not supported)",
            info.name);
  auto unsupported = [&]() {
    const std::string_view tag_name = tag < kTypeTagNames.size() ? kTypeTagNames[tag] : "unknown";
    fail(where_, "column '{}' has unsupported Arrow type {} (type tag {})", info.name, tag_name, tag);
  };
  if (tag != kTagUtf8 && tag != kTagBool && tag != kTagInt && tag != kTagFloatingPoint) unsupported();
  TBV_CHECK(field.vector(5, 4).count == 0, where_, "column '{}' has child fields (not supported)", info.name);
  if (tag == kTagUtf8) info.type = Type::Utf8;
  if (tag == kTagBool) info.type = Type::Bool;
  if (tag == kTagInt) {
    TBV_CHECK(type.has_value(), where_, "corrupt schema: column '{}' has no Int table", info.name);
    const auto bits = type->scalar<std::int32_t>(0, 0);
    const bool is_signed = type->scalar<std::uint8_t>(1, 0) != 0;  // absent = unsigned
    switch (bits) {
      case 8: info.type = is_signed ? Type::Int8 : Type::UInt8; break;
      case 16: info.type = is_signed ? Type::Int16 : Type::UInt16; break;
      case 32: info.type = is_signed ? Type::Int32 : Type::UInt32; break;
      case 64: info.type = is_signed ? Type::Int64 : Type::UInt64; break;
      default: fail(where_, "column '{}' has an Int type of {} bits", info.name, bits);
    }
  }
  if (tag == kTagFloatingPoint) {
    TBV_CHECK(type.has_value(), where_, "corrupt schema: column '{}' has no FloatingPoint table", info.name);
    switch (type->scalar<std::int16_t>(0, 0)) {  // absent = HALF
      case 0: info.type = Type::Float16; break;
      case 1: info.type = Type::Float32; break;
      case 2: info.type = Type::Float64; break;
      default: fail(where_, "column '{}' has an unknown floating-point precision", info.name);
    }
  }
  return info;
}

BatchPlan TableReaderImpl::plan_batch(const Block& block, std::size_t index) const {
  const std::size_t limit = footer_pos_;
  const std::string what = fmt::format("record batch {}", index);
  auto corrupt = [&](const std::string& detail) -> void { fail(where_, "corrupt {}: {}", what, detail); };

  if (block.offset < 8 || static_cast<std::uint64_t>(block.offset) + 8 > limit)
    corrupt("offset out of range");
  const auto start = static_cast<std::size_t>(block.offset);
  std::size_t prefix = 8;
  auto meta_length = load_le<std::int32_t>(bytes_.data() + start + 4);
  if (load_le<std::uint32_t>(bytes_.data() + start) != kContinuation) {  // pre-0.15 writers
    prefix = 4;
    meta_length = load_le<std::int32_t>(bytes_.data() + start);
  }
  if (meta_length <= 0 || static_cast<std::size_t>(meta_length) > limit - start - prefix)
    corrupt(fmt::format("metadata length {} out of range", meta_length));
  if (block.metadata_length < 0 || static_cast<std::size_t>(block.metadata_length) < prefix + meta_length ||
      static_cast<std::size_t>(block.metadata_length) > limit - start)
    corrupt(fmt::format("block metadata length {} out of range", block.metadata_length));

  const FlatBuffer meta(bytes_.subspan(start + prefix, static_cast<std::size_t>(meta_length)), where_, what);
  const FlatTable message = meta.root();
  const auto version = message.scalar<std::int16_t>(0, 0);
  if (version < kMinMetadataVersion || version > kMaxMetadataVersion)
    corrupt(fmt::format("unsupported message metadata version {}", version + 1));
  if (message.scalar<std::uint8_t>(1, 0) != kHeaderRecordBatch) corrupt("message is not a RecordBatch");
  const auto header = message.table(2);
  if (!header) corrupt("no RecordBatch header");
  const auto body_length = message.scalar<std::int64_t>(3, 0);
  const std::size_t body_start = start + static_cast<std::size_t>(block.metadata_length);
  if (body_length < 0 || static_cast<std::uint64_t>(body_length) > limit - body_start)
    corrupt(fmt::format("body length {} out of range", body_length));
  const auto body = bytes_.subspan(body_start, static_cast<std::size_t>(body_length));

  const auto rows = header->scalar<std::int64_t>(0, 0);
  if (rows < 0 || static_cast<std::uint64_t>(rows) > kMaxRows) corrupt(fmt::format("{} rows", rows));
  BatchPlan plan;
  plan.rows = static_cast<std::size_t>(rows);
  const FlatVector nodes = header->vector(1, 16);
  const FlatVector buffers = header->vector(2, 16);
  std::optional<Storage> codec;
  if (const auto compression = header->table(3)) {
    const auto tag = compression->scalar<std::int8_t>(0, kCodecLz4Frame);  // absent = LZ4_FRAME
    if (tag != kCodecLz4Frame && tag != kCodecZstd) corrupt(fmt::format("unknown compression codec {}", tag));
    if (compression->scalar<std::int8_t>(1, 0) != 0) corrupt("unsupported compression method");
    codec = tag == kCodecZstd ? Storage::Zstd : Storage::Lz4Frame;
  }
  if (header->vector(4, 8).count != 0) corrupt("variadic buffers are not supported");
  if (nodes.count != fields_.size())
    corrupt(fmt::format("{} field nodes for {} columns", nodes.count, fields_.size()));
  std::size_t expected_buffers = 0;
  for (const auto& f : fields_) expected_buffers += f.type == Type::Utf8 ? 3 : 2;
  if (buffers.count != expected_buffers)
    corrupt(fmt::format("{} buffers, expected {}", buffers.count, expected_buffers));

  std::size_t next_buffer = 0;
  for (std::size_t f = 0; f < fields_.size(); ++f) {
    const std::string field_what = fmt::format("{}, column '{}'", what, fields_[f].name);
    const std::uint8_t* node = meta.data() + nodes.data + 16 * f;
    const auto length = load_le<std::int64_t>(node);
    const auto nulls = load_le<std::int64_t>(node + 8);
    if (length != rows)
      corrupt(fmt::format("column '{}' has {} rows, the batch {}", fields_[f].name, length, rows));
    if (nulls < 0 || nulls > rows)
      corrupt(fmt::format("column '{}' has null count {}", fields_[f].name, nulls));
    FieldPlan field;
    field.null_count = static_cast<std::size_t>(nulls);
    field.validity = stored_buffer(body, meta, buffers, next_buffer++, codec, field_what);
    field.values = stored_buffer(body, meta, buffers, next_buffer++, codec, field_what);
    if (fields_[f].type == Type::Utf8)
      field.chars = stored_buffer(body, meta, buffers, next_buffer++, codec, field_what);
    check_field_sizes(field, fields_[f].type, plan.rows, field_what);
    plan.fields.push_back(field);
  }
  return plan;
}

StoredBuffer TableReaderImpl::stored_buffer(std::span<const std::uint8_t> body, const FlatBuffer& meta,
                                            const FlatVector& buffers, std::size_t index,
                                            std::optional<Storage> codec, const std::string& what) const {
  const std::uint8_t* entry = meta.data() + buffers.data + 16 * index;
  const auto offset = load_le<std::int64_t>(entry);
  const auto length = load_le<std::int64_t>(entry + 8);
  TBV_CHECK(offset >= 0 && length >= 0 && static_cast<std::uint64_t>(offset) <= body.size() &&
                static_cast<std::uint64_t>(length) <= body.size() - static_cast<std::uint64_t>(offset),
            where_, "corrupt {}: buffer {} (offset {}, length {}) lies outside the {}-byte body", what, index,
            offset, length, body.size());
  StoredBuffer buffer;
  buffer.payload = body.data() + offset;
  buffer.payload_size = static_cast<std::size_t>(length);
  buffer.decoded_size = buffer.payload_size;
  if (!codec || length == 0) return buffer;

  TBV_CHECK(length >= 8, where_, "corrupt {}: compressed buffer {} has only {} bytes", what, index, length);
  const auto decoded = load_le<std::int64_t>(buffer.payload);
  buffer.payload += 8;
  buffer.payload_size -= 8;
  buffer.decoded_size = buffer.payload_size;
  if (decoded == -1) return buffer;  // stored uncompressed
  TBV_CHECK(decoded >= 0, where_, "corrupt {}: buffer {} has uncompressed length {}", what, index, decoded);
  buffer.decoded_size = static_cast<std::size_t>(decoded);
  if (decoded == 0) {
    buffer.payload_size = 0;
    return buffer;
  }
  buffer.storage = *codec;
  TBV_CHECK(static_cast<std::uint64_t>(decoded) <= max_decoded_size(*codec, buffer.payload_size), where_,
            "corrupt {}: buffer {} claims {} bytes from {} compressed bytes", what, index, decoded,
            buffer.payload_size);
  if (*codec == Storage::Zstd) {
    // zstd frames usually state their size; check it before allocating anything.
    const auto stated = ZSTD_getFrameContentSize(buffer.payload, buffer.payload_size);
    TBV_CHECK(stated != ZSTD_CONTENTSIZE_ERROR, where_, "corrupt {}: buffer {} is not a zstd frame", what,
              index);
    TBV_CHECK(stated == ZSTD_CONTENTSIZE_UNKNOWN || stated == static_cast<std::uint64_t>(decoded), where_,
              "corrupt {}: buffer {} holds a zstd frame of {} bytes, expected {}", what, index, stated,
              decoded);
  }
  return buffer;
}

void TableReaderImpl::check_field_sizes(const FieldPlan& plan, Type type, std::size_t rows,
                                        const std::string& what) const {
  if (rows == 0) return;
  auto need = [&](const StoredBuffer& buffer, std::size_t bytes, std::string_view name) {
    TBV_CHECK(buffer.decoded_size >= bytes, where_, "corrupt {}: {} buffer has {} bytes, {} rows need {}",
              what, name, buffer.decoded_size, rows, bytes);
  };
  if (plan.validity.decoded_size > 0) need(plan.validity, bitmap_bytes(rows), "validity");
  TBV_CHECK(plan.null_count == 0 || plan.validity.decoded_size > 0, where_,
            "corrupt {}: {} nulls but no validity bitmap", what, plan.null_count);
  if (type == Type::Utf8)
    need(plan.values, (rows + 1) * 4, "offsets");
  else if (type == Type::Bool)
    need(plan.values, bitmap_bytes(rows), "bool");
  else
    need(plan.values, rows * type_width(type), "values");
}

void TableReaderImpl::decode_batch(const BatchPlan& batch, std::size_t row0, std::size_t index,
                                   Table& table) {
  if (batch.rows == 0) return;
  for (std::size_t f = 0; f < fields_.size(); ++f) {
    const FieldPlan& plan = batch.fields[f];
    Column& column = table.columns_[f];
    const std::string what = fmt::format("record batch {}, column '{}'", index, column.name_);
    decode_validity(plan, row0, batch.rows, column, what);
    if (column.type_ == Type::Utf8) {
      decode_utf8(plan, batch.rows, column, what);
    } else if (column.type_ == Type::Bool) {
      std::vector<std::uint8_t> bits(bitmap_bytes(batch.rows));
      decode(plan.values, bits.data(), bits.size(), what);
      std::uint8_t* out = column.data_.data() + row0;
      for (std::size_t i = 0; i < batch.rows; ++i) out[i] = bit_at(bits.data(), i);
    } else {
      const std::size_t width = type_width(column.type_);
      decode(plan.values, column.data_.data() + row0 * width, batch.rows * width, what);
    }
  }
}

void TableReaderImpl::decode_validity(const FieldPlan& plan, std::size_t row0, std::size_t rows,
                                      Column& column, const std::string& what) {
  if (!column.validity_.empty()) column.validity_.resize(row0, true);  // earlier batches without nulls
  if (plan.validity.decoded_size == 0) return;
  std::vector<std::uint8_t> bits(bitmap_bytes(rows));
  decode(plan.validity, bits.data(), bits.size(), what);
  std::size_t nulls = 0;
  for (std::size_t i = 0; i < rows; ++i) nulls += bit_at(bits.data(), i) ? 0 : 1;
  TBV_CHECK(nulls == plan.null_count, where_,
            "corrupt {}: null count {} but the validity bitmap has {} nulls", what, plan.null_count, nulls);
  if (nulls == 0) return;
  column.validity_.resize(row0, true);
  column.validity_.reserve(row0 + rows);
  for (std::size_t i = 0; i < rows; ++i) column.validity_.push_back(bit_at(bits.data(), i));
}

void TableReaderImpl::decode_utf8(const FieldPlan& plan, std::size_t rows, Column& column,
                                  const std::string& what) {
  std::vector<std::int32_t> offsets(rows + 1);
  decode(plan.values, reinterpret_cast<std::uint8_t*>(offsets.data()), offsets.size() * 4, what);
  TBV_CHECK(offsets[0] >= 0, where_, "corrupt {}: first string offset {}", what, offsets[0]);
  for (std::size_t i = 0; i < rows; ++i)
    TBV_CHECK(offsets[i + 1] >= offsets[i], where_, "corrupt {}: string offsets decrease at row {}", what, i);
  const auto end = static_cast<std::size_t>(offsets[rows]);
  TBV_CHECK(end <= plan.chars.decoded_size, where_,
            "corrupt {}: string offsets reach {} but the character buffer has {} bytes", what, end,
            plan.chars.decoded_size);
  const std::size_t begin = static_cast<std::size_t>(offsets[0]);
  const std::size_t base = column.data_.size();
  TBV_CHECK(base + (end - begin) <= static_cast<std::size_t>(INT32_MAX), where_,
            "column '{}' exceeds 2 GiB of characters", column.name_);
  std::vector<std::uint8_t> chars(end);
  decode(plan.chars, chars.data(), end, what);
  column.data_.insert(column.data_.end(), chars.begin() + static_cast<std::ptrdiff_t>(begin), chars.end());
  for (std::size_t i = 1; i <= rows; ++i)
    column.offsets_.push_back(static_cast<std::int32_t>(base + static_cast<std::size_t>(offsets[i]) - begin));
}

void TableReaderImpl::decode(const StoredBuffer& buffer, std::uint8_t* dst, std::size_t needed,
                             const std::string& what) {
  TBV_CHECK(needed <= buffer.decoded_size, where_, "corrupt {}: buffer too short", what);
  if (needed == 0) return;
  if (buffer.storage == Storage::Raw) {
    std::memcpy(dst, buffer.payload, needed);
    return;
  }
  std::uint8_t* out = dst;
  if (buffer.decoded_size != needed) {  // padded buffer: decode all of it, keep what is needed
    scratch_.resize(buffer.decoded_size);
    out = scratch_.data();
  }
  if (buffer.storage == Storage::Lz4Frame)
    decompress_lz4(buffer, out, what);
  else
    decompress_zstd(buffer, out, what);
  if (out != dst) std::memcpy(dst, out, needed);
}

void TableReaderImpl::decompress_lz4(const StoredBuffer& buffer, std::uint8_t* dst, const std::string& what) {
  if (!lz4_) {
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION)))
      fail(where_, "cannot create an LZ4 decompression context");
    lz4_.reset(ctx);
  }
  // One context for the whole frame: linked blocks refer back to earlier output.
  std::size_t produced = 0;
  std::size_t consumed = 0;
  while (true) {
    std::size_t out_size = buffer.decoded_size - produced;
    std::size_t in_size = buffer.payload_size - consumed;
    const std::size_t hint =
        LZ4F_decompress(lz4_.get(), dst + produced, &out_size, buffer.payload + consumed, &in_size, nullptr);
    if (LZ4F_isError(hint)) {
      LZ4F_resetDecompressionContext(lz4_.get());
      fail(where_, "corrupt {}: LZ4 frame: {}", what, LZ4F_getErrorName(hint));
    }
    produced += out_size;
    consumed += in_size;
    if (hint == 0) break;  // frame complete
    if (out_size == 0 && in_size == 0) {
      LZ4F_resetDecompressionContext(lz4_.get());
      fail(where_, "corrupt {}: LZ4 frame is truncated or longer than its stated {} bytes", what,
           buffer.decoded_size);
    }
  }
  TBV_CHECK(produced == buffer.decoded_size, where_, "corrupt {}: LZ4 frame gave {} bytes, expected {}", what,
            produced, buffer.decoded_size);
}

void TableReaderImpl::decompress_zstd(const StoredBuffer& buffer, std::uint8_t* dst,
                                      const std::string& what) {
  if (!zstd_) {
    zstd_.reset(ZSTD_createDCtx());
    TBV_CHECK(zstd_ != nullptr, where_, "cannot create a zstd decompression context");
  }
  const std::size_t result =
      ZSTD_decompressDCtx(zstd_.get(), dst, buffer.decoded_size, buffer.payload, buffer.payload_size);
  TBV_CHECK(!ZSTD_isError(result), where_, "corrupt {}: zstd frame: {}", what, ZSTD_getErrorName(result));
  TBV_CHECK(result == buffer.decoded_size, where_, "corrupt {}: zstd frame gave {} bytes, expected {}", what,
            result, buffer.decoded_size);
}

Table Table::read_bytes(std::string_view bytes, const std::string& where) {
  return TableReaderImpl(bytes, where).read();
}

Table Table::read_file(const std::filesystem::path& path) {
  const std::string bytes = tbv::read_file(path);
  return read_bytes(bytes, path.string());
}

}  // namespace tbv::feather
