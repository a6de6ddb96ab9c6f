#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace mantafsi::http {

/// An HTTP request as the API handler sees it: transport-independent, fully read.
struct Request {
    std::string method;  ///< Upper-case method, e.g. "GET".
    std::string target;  ///< Request target as sent: path and query, still percent-encoded.
    std::vector<std::pair<std::string, std::string>> headers;  ///< Names in lower case.
    std::string body;  ///< Entity body (already limited by HttpLimits::maxBodyBytes).

    /// First value of a header (name in lower case), or "" when absent.
    std::string_view header(std::string_view lowerName) const;
};

/// A file opened for a response; closes its descriptor when the last owner lets go.
class OpenFile {
  public:
    explicit OpenFile(int fd) : fd_(fd) {}
    ~OpenFile();
    OpenFile(const OpenFile&) = delete;
    OpenFile& operator=(const OpenFile&) = delete;
    /// The descriptor (owned by this object).
    int fd() const { return fd_; }
    /// Takes the descriptor away from this object (the caller closes it).
    int release() { return std::exchange(fd_, -1); }

  private:
    int fd_;
};

/// An HTTP response from the API handler. Exactly one of: `body`, a file slice, or an event
/// stream (`sseJobId` not empty) that the transport keeps open.
struct Response {
    int status = 200;  ///< HTTP status code.
    std::vector<std::pair<std::string, std::string>>
        headers;                     ///< Extra headers (Content-Type included).
    std::string body;                ///< Entity body.
    std::shared_ptr<OpenFile> file;  ///< File to send instead of `body`.
    std::uint64_t fileOffset = 0;    ///< First byte of the file slice.
    std::uint64_t fileLength = 0;    ///< Bytes of the file slice.
    std::string sseJobId;            ///< Stream this job's events.
    std::string sseLastEventId;      ///< Last-Event-ID the client sent.
    bool close = false;              ///< Close the connection after sending.

    /// Sets (replacing) a header.
    void set(std::string name, std::string value);
    /// Value of a header set on this response, or "".
    std::string_view get(std::string_view name) const;
};

}  // namespace mantafsi::http
