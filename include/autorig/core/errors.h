#pragma once
// The small exception hierarchy of autorig. Each class maps to one CLI exit code
// (docs/cli.md): InputError 2, RigError 3, OutputError 4. Messages name the file
// and the problem in one line, so the CLI can print them as they are.
#include <stdexcept>
#include <string>

namespace autorig {

class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
    virtual int exit_code() const noexcept { return 3; }
};

/// The input (mesh, skeleton, motion, options file) is unreadable or invalid. Exit 2.
class InputError : public Error {
public:
    using Error::Error;
    int exit_code() const noexcept override { return 2; }
};

/// The input was fine but rigging could not produce a result. Exit 3.
class RigError : public Error {
public:
    using Error::Error;
    int exit_code() const noexcept override { return 3; }
};

/// An output file could not be written. Exit 4.
class OutputError : public Error {
public:
    using Error::Error;
    int exit_code() const noexcept override { return 4; }
};

/// Work was cancelled through Progress::cancel (SIGINT in the CLI). Exit 130.
class Cancelled : public Error {
public:
    Cancelled() : Error("cancelled") {}
    int exit_code() const noexcept override { return 130; }
};

} // namespace autorig
