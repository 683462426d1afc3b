// tbv-shard: WebDataset tar shards and the corpus manifest (pipeline/corpus/corpus_shards.h).
#include "corpus/corpus_shards.h"

int main(int argc, char** argv) {
  return tbv::run_shard_main(argc, argv);
}
