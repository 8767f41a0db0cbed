#pragma once
// handtrack-bench's subcommands, one file each; main.cc dispatches on the
// first argument. Each parses and validates its flags, calls the
// evaluation in handtrack/eval/ and prints or writes its results.

namespace handtrack {
namespace bench {

void Reinit(int argc, char** argv);       // reinit.cc
void Segmenter(int argc, char** argv);    // segmenter.cc
void Track(int argc, char** argv);        // track.cc
void Synthetic(int argc, char** argv);    // synthetic.cc
void Fingerpaint(int argc, char** argv);  // fingerpaint.cc
void Speed(int argc, char** argv);        // speed.cc
void Foreign(int argc, char** argv);      // foreign.cc
void Dataset(int argc, char** argv);      // dataset.cc

}  // namespace bench
}  // namespace handtrack
