#include <png.h>

#include <cstring>
#include <fstream>
#include <string>

#include "mantafsi/render/Image.hpp"
#include "mantafsi/render/RenderError.hpp"

namespace mantafsi::render {

namespace {

// libpng reports errors through a callback; throwing from it unwinds through C frames, which
// libpng's own documentation forbids, so errors are recorded and longjmp'd as libpng expects.
struct PngErrorState {
    std::string message;
};

void onPngError(png_structp png, png_const_charp msg) {
    auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
    state->message = msg;
    png_longjmp(png, 1);
}

void onPngWarning(png_structp, png_const_charp) {}

void appendBytes(png_structp png, png_bytep data, png_size_t length) {
    auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
    out->insert(out->end(), data, data + length);
}

void flushNothing(png_structp) {}

struct ReadCursor {
    const std::vector<std::uint8_t>* bytes;
    std::size_t offset;
};

void readBytes(png_structp png, png_bytep data, png_size_t length) {
    auto* cur = static_cast<ReadCursor*>(png_get_io_ptr(png));
    if (cur->offset + length > cur->bytes->size()) {
        png_error(png, "truncated PNG data");
    }
    std::memcpy(data, cur->bytes->data() + cur->offset, length);
    cur->offset += length;
}

}  // namespace

std::vector<std::uint8_t> encodePng(const Image& image) {
    if (image.width <= 0 || image.height <= 0 ||
        image.rgba.size() != static_cast<std::size_t>(image.width) * image.height * 4) {
        throw RenderError(
            "encodePng: image is empty or its pixel buffer does not match width × height");
    }
    std::vector<std::uint8_t> out;
    PngErrorState err;
    png_structp png =
        png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, onPngError, onPngWarning);
    if (png == nullptr) {
        throw RenderError("encodePng: libpng could not allocate a writer");
    }
    png_infop info = png_create_info_struct(png);
    std::vector<png_const_bytep> rows(static_cast<std::size_t>(image.height));
    if (info == nullptr || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        throw RenderError("encodePng: libpng failed: " + err.message);
    }
    png_set_write_fn(png, &out, appendBytes, flushNothing);
    png_set_IHDR(png, info, static_cast<png_uint_32>(image.width),
                 static_cast<png_uint_32>(image.height), 8, PNG_COLOR_TYPE_RGB_ALPHA,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_compression_level(png, 6);
    for (int y = 0; y < image.height; ++y) {
        rows[static_cast<std::size_t>(y)] = image.pixel(0, y);
    }
    png_write_info(png, info);
    png_write_rows(png, const_cast<png_bytepp>(rows.data()),
                   static_cast<png_uint_32>(image.height));
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return out;
}

Image decodePng(const std::vector<std::uint8_t>& bytes) {
    if (bytes.size() < 8 || png_sig_cmp(bytes.data(), 0, 8) != 0) {
        throw RenderError("decodePng: data is not a PNG (bad signature)");
    }
    PngErrorState err;
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, onPngError, onPngWarning);
    if (png == nullptr) {
        throw RenderError("decodePng: libpng could not allocate a reader");
    }
    png_infop info = png_create_info_struct(png);
    Image image;
    std::vector<png_bytep> rows;
    ReadCursor cursor{&bytes, 0};
    if (info == nullptr || setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, &info, nullptr);
        throw RenderError("decodePng: libpng failed: " + err.message);
    }
    png_set_read_fn(png, &cursor, readBytes);
    png_read_info(png, info);
    const png_uint_32 w = png_get_image_width(png, info);
    const png_uint_32 h = png_get_image_height(png, info);
    png_set_expand(png);
    png_set_strip_16(png);
    png_set_gray_to_rgb(png);
    png_set_add_alpha(png, 0xff, PNG_FILLER_AFTER);
    png_read_update_info(png, info);
    image.width = static_cast<int>(w);
    image.height = static_cast<int>(h);
    image.rgba.resize(static_cast<std::size_t>(w) * h * 4);
    rows.resize(h);
    for (png_uint_32 y = 0; y < h; ++y) {
        rows[y] = image.pixel(0, static_cast<int>(y));
    }
    png_read_image(png, rows.data());
    png_read_end(png, nullptr);
    png_destroy_read_struct(&png, &info, nullptr);
    return image;
}

void writePng(const Image& image, const std::filesystem::path& path) {
    const std::vector<std::uint8_t> bytes = encodePng(image);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    if (!out) {
        throw RenderError("cannot write PNG file '" + path.string() + "'");
    }
}

}  // namespace mantafsi::render
