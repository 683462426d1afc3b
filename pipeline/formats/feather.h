#pragma once
// Feather V2 (the Arrow IPC *file* format): the reader and writer tbvgen needs for AV2/TbV logs,
// written from the Arrow format specification. Flat schemas only: Int8..Int64, UInt8..UInt64,
// Float16/32/64, Bool and Utf8 columns, with validity bitmaps, any number of record batches and
// per-buffer body compression (LZ4_FRAME, ZSTD, or none). Files are untrusted: every offset and
// length is checked, and a corrupt file gives a tbv::Error naming the file, never a crash.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace tbv::feather {

// clang-format off
enum class Type : std::uint8_t {
  Int8, Int16, Int32, Int64, UInt8, UInt16, UInt32, UInt64,
  Float16, Float32, Float64, Bool, Utf8
};
// clang-format on
/// "int64", "float16", "utf8", ...
std::string_view type_name(Type type);
/// Bytes per value of a fixed-width type as Column stores it (bool: 1); 0 for Utf8.
std::size_t type_width(Type type);

namespace detail {
/// The column types whose storage is an array of T: {primary, alternative}. uint16_t also views
/// Float16 bit patterns and uint8_t also views Bool bytes; other types have no alternative.
template <typename T>
constexpr std::pair<Type, Type> storage_types() {
  // clang-format off
  if constexpr (std::is_same_v<T, std::int8_t>) return {Type::Int8, Type::Int8};
  else if constexpr (std::is_same_v<T, std::int16_t>) return {Type::Int16, Type::Int16};
  else if constexpr (std::is_same_v<T, std::int32_t>) return {Type::Int32, Type::Int32};
  else if constexpr (std::is_same_v<T, std::int64_t>) return {Type::Int64, Type::Int64};
  else if constexpr (std::is_same_v<T, std::uint8_t>) return {Type::UInt8, Type::Bool};
  else if constexpr (std::is_same_v<T, std::uint16_t>) return {Type::UInt16, Type::Float16};
  else if constexpr (std::is_same_v<T, std::uint32_t>) return {Type::UInt32, Type::UInt32};
  else if constexpr (std::is_same_v<T, std::uint64_t>) return {Type::UInt64, Type::UInt64};
  else if constexpr (std::is_same_v<T, float>) return {Type::Float32, Type::Float32};
  else if constexpr (std::is_same_v<T, double>) return {Type::Float64, Type::Float64};
  else static_assert(sizeof(T) == 0, "no Feather column stores this C++ type");
  // clang-format on
}
}  // namespace detail

enum class Compression : std::uint8_t { None, Lz4Frame, Zstd };

/// One column, all record batches concatenated.
/// Fixed-width values are stored as little-endian bytes of the Arrow type (float16 as its raw
/// 16-bit pattern, bool as one byte per row, 0 or 1); strings as offsets + characters.
class Column {
 public:
  Column() = default;
  Column(std::string name, Type type) : name_(std::move(name)), type_(type) {}

  const std::string& name() const { return name_; }
  Type type() const { return type_; }
  std::size_t size() const { return rows_; }

  /// Validity (false = null). All rows are valid when the file had no validity bitmap.
  bool is_valid(std::size_t row) const;
  std::size_t null_count() const;

  /// The values as their exact storage type. Throws tbv::Error if T does not match type():
  /// int8_t..uint64_t, float (Float32), double (Float64), uint16_t (Float16 bit patterns and
  /// UInt16), uint8_t (UInt8 and Bool).
  template <typename T>
  std::span<const T> values() const;

  /// Any numeric or bool column converted to double / float (float16 decoded).
  std::vector<double> to_doubles() const;
  std::vector<float> to_floats() const;
  /// Utf8 row i.
  std::string_view string_at(std::size_t row) const;
  std::vector<std::string> strings() const;

  // --- building (used by the reader and by TableWriter users) ---
  static Column int8s(std::string name, std::span<const std::int8_t> v);
  static Column int16s(std::string name, std::span<const std::int16_t> v);
  static Column uint32s(std::string name, std::span<const std::uint32_t> v);
  static Column uint64s(std::string name, std::span<const std::uint64_t> v);
  /// Float16 column from raw binary16 bit patterns (no rounding).
  static Column float16_bits(std::string name, std::span<const std::uint16_t> v);
  static Column int64s(std::string name, std::span<const std::int64_t> v);
  static Column int32s(std::string name, std::span<const std::int32_t> v);
  static Column uint8s(std::string name, std::span<const std::uint8_t> v);
  static Column uint16s(std::string name, std::span<const std::uint16_t> v);
  static Column float16s(std::string name, std::span<const float> v);  // rounded to nearest even
  static Column float32s(std::string name, std::span<const float> v);
  static Column float64s(std::string name, std::span<const double> v);
  static Column bools(std::string name, std::span<const bool> v);
  static Column utf8(std::string name, std::span<const std::string> v);
  /// Generic form: raw little-endian value bytes (rows * width), optional validity (one bool per row).
  static Column from_raw(std::string name, Type type, std::size_t rows, std::vector<std::uint8_t> data,
                         std::vector<bool> validity = {});
  /// Marks rows as null (false) or valid; one entry per row, or empty for "all valid".
  void set_validity(std::vector<bool> validity);

  /// Same name, type, rows, validity and value bytes.
  bool operator==(const Column& other) const;

 private:
  friend class Table;
  friend class TableReaderImpl;
  friend class TableWriterImpl;
  std::string name_;
  Type type_ = Type::Int64;
  std::size_t rows_ = 0;
  std::vector<std::uint8_t> data_;     // fixed-width values, or Utf8 characters
  std::vector<std::int32_t> offsets_;  // Utf8 only: rows + 1 entries
  std::vector<bool> validity_;         // empty = all valid
  std::string source_;                 // file the column was read from (for error messages)

  void check_access(std::pair<Type, Type> accepted) const;
};

template <typename T>
std::span<const T> Column::values() const {
  check_access(detail::storage_types<T>());
  // data_ comes from operator new, so it is aligned for every fixed-width type.
  return {reinterpret_cast<const T*>(data_.data()), rows_};
}

/// A whole Feather file in memory.
class Table {
 public:
  Table() = default;

  /// Reads and validates a file. Errors: tbv::Error(path, "...").
  static Table read_file(const std::filesystem::path& path);
  /// Same, from bytes already in memory; `where` names the source in errors.
  static Table read_bytes(std::string_view bytes, const std::string& where);

  std::size_t num_rows() const { return rows_; }
  std::size_t num_columns() const { return columns_.size(); }
  std::size_t num_batches() const { return batches_; }
  const std::vector<Column>& columns() const { return columns_; }
  /// Schema-level custom metadata (e.g. the "pandas" key written by pyarrow).
  const std::vector<std::pair<std::string, std::string>>& metadata() const { return metadata_; }

  bool has_column(std::string_view name) const;
  /// Throws tbv::Error(source, "column 'x' is missing") when absent.
  const Column& column(std::string_view name) const;
  /// Typed access by name, with a clear error on a missing column or a wrong type
  /// ("column 'x' has type float16, expected int64").
  template <typename T>
  std::span<const T> values(std::string_view name) const {
    return column_of(name, type_for<T>()).template values<T>();
  }
  /// Numeric column as doubles / floats, whatever its numeric type.
  std::vector<double> doubles(std::string_view name) const { return column(name).to_doubles(); }
  std::vector<float> floats(std::string_view name) const { return column(name).to_floats(); }
  std::vector<std::string> strings(std::string_view name) const;

  /// Where this table came from (file path), used in error messages.
  const std::string& source() const { return source_; }

  // --- building ---
  /// Adds a column; all columns must have the same number of rows.
  void add_column(Column column);
  void add_metadata(std::string key, std::string value) {
    metadata_.emplace_back(std::move(key), std::move(value));
  }

 private:
  friend class TableReaderImpl;
  // The one column type T views, or nullopt when T views two types (uint8_t, uint16_t): then
  // Column::values<T> checks.
  template <typename T>
  static std::optional<Type> type_for() {
    constexpr auto types = detail::storage_types<T>();
    if constexpr (types.first != types.second)
      return std::nullopt;
    else
      return types.first;
  }
  const Column& column_of(std::string_view name, std::optional<Type> expected) const;
  std::vector<Column> columns_;
  std::vector<std::pair<std::string, std::string>> metadata_;
  std::size_t rows_ = 0;
  std::size_t batches_ = 0;
  std::string source_;
};

struct WriteOptions {
  Compression compression = Compression::Lz4Frame;
  std::size_t max_batch_rows = 65536;  // pyarrow's batch size; longer tables get several batches
};

/// Serialises a table as a Feather V2 file (deterministic: same table, same bytes).
std::string write_bytes(const Table& table, const WriteOptions& options = {});
/// Writes atomically (core/files.h).
void write_file(const Table& table, const std::filesystem::path& path, const WriteOptions& options = {});

/// IEEE binary16 <-> float (round to nearest even on the way in).
float half_to_float(std::uint16_t bits);
std::uint16_t float_to_half(float value);

}  // namespace tbv::feather
