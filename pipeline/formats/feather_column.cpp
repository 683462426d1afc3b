// Column and Table in memory: builders, typed access, conversions, float16.
#include <algorithm>
#include <bit>
#include <cstring>

#include "core/error.h"
#include "formats/feather.h"

namespace tbv::feather {

std::string_view type_name(Type type) {
  switch (type) {
    case Type::Int8: return "int8";
    case Type::Int16: return "int16";
    case Type::Int32: return "int32";
    case Type::Int64: return "int64";
    case Type::UInt8: return "uint8";
    case Type::UInt16: return "uint16";
    case Type::UInt32: return "uint32";
    case Type::UInt64: return "uint64";
    case Type::Float16: return "float16";
    case Type::Float32: return "float32";
    case Type::Float64: return "float64";
    case Type::Bool: return "bool";
    case Type::Utf8: return "utf8";
  }
  return "unknown";
}

std::size_t type_width(Type type) {
  switch (type) {
    case Type::Int8:
    case Type::UInt8:
    case Type::Bool: return 1;
    case Type::Int16:
    case Type::UInt16:
    case Type::Float16: return 2;
    case Type::Int32:
    case Type::UInt32:
    case Type::Float32: return 4;
    case Type::Int64:
    case Type::UInt64:
    case Type::Float64: return 8;
    case Type::Utf8: return 0;
  }
  return 0;
}

// --- float16 -------------------------------------------------------------------------------

float half_to_float(std::uint16_t bits) {
  const std::uint32_t sign = static_cast<std::uint32_t>(bits & 0x8000u) << 16;
  const std::uint32_t exponent = (bits >> 10) & 0x1fu;
  const std::uint32_t mantissa = bits & 0x3ffu;
  if (exponent == 0) {
    // Zero or subnormal: mantissa * 2^-24, exact in float.
    const float magnitude = static_cast<float>(mantissa) * 0x1p-24f;
    return sign ? -magnitude : magnitude;
  }
  if (exponent == 31) return std::bit_cast<float>(sign | 0x7f800000u | (mantissa << 13));
  return std::bit_cast<float>(sign | ((exponent + 112u) << 23) | (mantissa << 13));
}

namespace {
// Drops the low `shift` bits of `value`, rounding to nearest, ties to even.
std::uint32_t shift_round_even(std::uint32_t value, unsigned shift) {
  const std::uint32_t kept = value >> shift;
  const std::uint32_t rest = value & ((1u << shift) - 1u);
  const std::uint32_t half = 1u << (shift - 1);
  return (rest > half || (rest == half && (kept & 1u))) ? kept + 1 : kept;
}
}  // namespace

std::uint16_t float_to_half(float value) {
  const std::uint32_t x = std::bit_cast<std::uint32_t>(value);
  const auto sign = static_cast<std::uint16_t>((x >> 16) & 0x8000u);
  const std::uint32_t magnitude = x & 0x7fffffffu;
  if (magnitude > 0x7f800000u)  // NaN: keep it a (quiet) NaN, keep the top payload bits
    return static_cast<std::uint16_t>(sign | 0x7e00u | ((magnitude >> 13) & 0x3ffu));
  if (magnitude >= 0x477ff000u) return sign | 0x7c00u;  // >= 65520 rounds to infinity
  if (magnitude < 0x38800000u) {                        // below 2^-14: half subnormal or zero
    const std::uint32_t exponent = magnitude >> 23;
    if (exponent < 102) return sign;  // below 2^-25 (ties at 2^-25 also go to even zero)
    const std::uint32_t mantissa = (magnitude & 0x7fffffu) | 0x800000u;
    return static_cast<std::uint16_t>(sign | shift_round_even(mantissa, 126 - exponent));
  }
  // Normal: rebias the exponent, round the mantissa; a carry correctly bumps the exponent.
  const std::uint32_t rebased = magnitude - (112u << 23);
  return static_cast<std::uint16_t>(sign | shift_round_even(rebased, 13));
}

// --- Column --------------------------------------------------------------------------------

namespace {
template <typename T>
Column fixed_column(std::string name, Type type, std::span<const T> v) {
  std::vector<std::uint8_t> bytes(v.size_bytes());
  if (!v.empty()) std::memcpy(bytes.data(), v.data(), v.size_bytes());
  return Column::from_raw(std::move(name), type, v.size(), std::move(bytes));
}

template <typename T>
T load(const std::uint8_t* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  return value;
}

// Every numeric value as double, in one pass over the bytes (no per-row dispatch).
template <typename Out>
std::vector<Out> convert_all(const std::string& where, const std::string& name, Type type,
                             const std::vector<std::uint8_t>& data, std::size_t rows) {
  std::vector<Out> out(rows);
  const std::uint8_t* p = data.data();
  auto each = [&]<typename T>(T*) {
    for (std::size_t i = 0; i < rows; ++i) out[i] = static_cast<Out>(load<T>(p + i * sizeof(T)));
  };
  switch (type) {
    case Type::Int8: each(static_cast<std::int8_t*>(nullptr)); break;
    case Type::Int16: each(static_cast<std::int16_t*>(nullptr)); break;
    case Type::Int32: each(static_cast<std::int32_t*>(nullptr)); break;
    case Type::Int64: each(static_cast<std::int64_t*>(nullptr)); break;
    case Type::UInt8:
    case Type::Bool: each(static_cast<std::uint8_t*>(nullptr)); break;
    case Type::UInt16: each(static_cast<std::uint16_t*>(nullptr)); break;
    case Type::UInt32: each(static_cast<std::uint32_t*>(nullptr)); break;
    case Type::UInt64: each(static_cast<std::uint64_t*>(nullptr)); break;
    case Type::Float32: each(static_cast<float*>(nullptr)); break;
    case Type::Float64: each(static_cast<double*>(nullptr)); break;
    case Type::Float16:
      for (std::size_t i = 0; i < rows; ++i)
        out[i] = static_cast<Out>(half_to_float(load<std::uint16_t>(p + 2 * i)));
      break;
    case Type::Utf8: fail(where, "column '{}' has type utf8, expected a numeric type", name);
  }
  return out;
}
}  // namespace

bool Column::is_valid(std::size_t row) const {
  TBV_CHECK(row < rows_, source_, "row {} out of range for column '{}' ({} rows)", row, name_, rows_);
  return validity_.empty() || validity_[row];
}

std::size_t Column::null_count() const {
  return static_cast<std::size_t>(std::count(validity_.begin(), validity_.end(), false));
}

void Column::check_access(std::pair<Type, Type> accepted) const {
  if (type_ == accepted.first || type_ == accepted.second) return;
  if (accepted.first == accepted.second)
    fail(source_, "column '{}' has type {}, expected {}", name_, type_name(type_), type_name(accepted.first));
  fail(source_, "column '{}' has type {}, expected {} or {}", name_, type_name(type_),
       type_name(accepted.first), type_name(accepted.second));
}

std::vector<double> Column::to_doubles() const {
  return convert_all<double>(source_, name_, type_, data_, rows_);
}

std::vector<float> Column::to_floats() const {
  return convert_all<float>(source_, name_, type_, data_, rows_);
}

std::string_view Column::string_at(std::size_t row) const {
  TBV_CHECK(type_ == Type::Utf8, source_, "column '{}' has type {}, expected utf8", name_, type_name(type_));
  TBV_CHECK(row < rows_, source_, "row {} out of range for column '{}' ({} rows)", row, name_, rows_);
  const auto begin = static_cast<std::size_t>(offsets_[row]);
  const auto end = static_cast<std::size_t>(offsets_[row + 1]);
  return {reinterpret_cast<const char*>(data_.data()) + begin, end - begin};
}

std::vector<std::string> Column::strings() const {
  TBV_CHECK(type_ == Type::Utf8, source_, "column '{}' has type {}, expected utf8", name_, type_name(type_));
  std::vector<std::string> out;
  out.reserve(rows_);
  for (std::size_t i = 0; i < rows_; ++i) out.emplace_back(string_at(i));
  return out;
}

Column Column::int8s(std::string name, std::span<const std::int8_t> v) {
  return fixed_column(std::move(name), Type::Int8, v);
}
Column Column::int16s(std::string name, std::span<const std::int16_t> v) {
  return fixed_column(std::move(name), Type::Int16, v);
}
Column Column::int32s(std::string name, std::span<const std::int32_t> v) {
  return fixed_column(std::move(name), Type::Int32, v);
}
Column Column::int64s(std::string name, std::span<const std::int64_t> v) {
  return fixed_column(std::move(name), Type::Int64, v);
}
Column Column::uint8s(std::string name, std::span<const std::uint8_t> v) {
  return fixed_column(std::move(name), Type::UInt8, v);
}
Column Column::uint16s(std::string name, std::span<const std::uint16_t> v) {
  return fixed_column(std::move(name), Type::UInt16, v);
}
Column Column::uint32s(std::string name, std::span<const std::uint32_t> v) {
  return fixed_column(std::move(name), Type::UInt32, v);
}
Column Column::uint64s(std::string name, std::span<const std::uint64_t> v) {
  return fixed_column(std::move(name), Type::UInt64, v);
}
Column Column::float16_bits(std::string name, std::span<const std::uint16_t> v) {
  return fixed_column(std::move(name), Type::Float16, v);
}
Column Column::float16s(std::string name, std::span<const float> v) {
  std::vector<std::uint16_t> bits(v.size());
  std::transform(v.begin(), v.end(), bits.begin(), float_to_half);
  return fixed_column(std::move(name), Type::Float16, std::span<const std::uint16_t>(bits));
}
Column Column::float32s(std::string name, std::span<const float> v) {
  return fixed_column(std::move(name), Type::Float32, v);
}
Column Column::float64s(std::string name, std::span<const double> v) {
  return fixed_column(std::move(name), Type::Float64, v);
}

Column Column::bools(std::string name, std::span<const bool> v) {
  std::vector<std::uint8_t> bytes(v.size());
  std::transform(v.begin(), v.end(), bytes.begin(), [](bool b) { return std::uint8_t{b}; });
  return from_raw(std::move(name), Type::Bool, v.size(), std::move(bytes));
}

Column Column::utf8(std::string name, std::span<const std::string> v) {
  Column column(std::move(name), Type::Utf8);
  column.rows_ = v.size();
  column.offsets_.reserve(v.size() + 1);
  column.offsets_.push_back(0);
  std::size_t total = 0;
  for (const auto& s : v) {
    total += s.size();
    TBV_CHECK(total <= static_cast<std::size_t>(INT32_MAX), "",
              "utf8 column '{}' exceeds 2 GiB of characters", column.name_);
    column.offsets_.push_back(static_cast<std::int32_t>(total));
  }
  column.data_.reserve(total);
  for (const auto& s : v) column.data_.insert(column.data_.end(), s.begin(), s.end());
  return column;
}

Column Column::from_raw(std::string name, Type type, std::size_t rows, std::vector<std::uint8_t> data,
                        std::vector<bool> validity) {
  TBV_CHECK(type != Type::Utf8, "", "column '{}': from_raw cannot build utf8 columns (use Column::utf8)",
            name);
  TBV_CHECK(data.size() == rows * type_width(type), "", "column '{}': {} bytes for {} rows of {}", name,
            data.size(), rows, type_name(type));
  if (type == Type::Bool)
    TBV_CHECK(std::all_of(data.begin(), data.end(), [](std::uint8_t b) { return b <= 1; }), "",
              "column '{}': bool bytes must be 0 or 1", name);
  Column column(std::move(name), type);
  column.rows_ = rows;
  column.data_ = std::move(data);
  column.set_validity(std::move(validity));
  return column;
}

void Column::set_validity(std::vector<bool> validity) {
  TBV_CHECK(validity.empty() || validity.size() == rows_, "", "column '{}': {} validity entries for {} rows",
            name_, validity.size(), rows_);
  validity_ = std::move(validity);
}

bool Column::operator==(const Column& other) const {
  auto validity_of = [](const Column& c) {
    return c.validity_.empty() ? std::vector<bool>(c.rows_, true) : c.validity_;
  };
  return name_ == other.name_ && type_ == other.type_ && rows_ == other.rows_ && data_ == other.data_ &&
         offsets_ == other.offsets_ && validity_of(*this) == validity_of(other);
}

// --- Table ---------------------------------------------------------------------------------

bool Table::has_column(std::string_view name) const {
  return std::any_of(columns_.begin(), columns_.end(), [&](const Column& c) { return c.name() == name; });
}

const Column& Table::column(std::string_view name) const {
  for (const auto& c : columns_)
    if (c.name() == name) return c;
  fail(source_, "column '{}' is missing", name);
}

const Column& Table::column_of(std::string_view name, std::optional<Type> expected) const {
  const Column& c = column(name);
  if (expected && c.type() != *expected)
    fail(source_, "column '{}' has type {}, expected {}", name, type_name(c.type()), type_name(*expected));
  return c;
}

std::vector<std::string> Table::strings(std::string_view name) const {
  return column_of(name, Type::Utf8).strings();
}

void Table::add_column(Column column) {
  TBV_CHECK(!has_column(column.name()), source_, "column '{}' is already in the table", column.name());
  TBV_CHECK(columns_.empty() || column.size() == rows_, source_, "column '{}' has {} rows, the table has {}",
            column.name(), column.size(), rows_);
  rows_ = column.size();
  columns_.push_back(std::move(column));
}

}  // namespace tbv::feather
