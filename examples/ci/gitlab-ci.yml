# litmus's conformance run and a dump, sharded over GitLab's parallel jobs, then merged.
# Copy to .gitlab-ci.yml. `--shard auto` reads CI_NODE_INDEX (1-based) and CI_NODE_TOTAL, which
# `parallel: N` sets; it refuses to run when only one of them is set, so a mis-set job cannot
# pass by running everything. The merge job gets every shard's artifacts in its own folder.
stages: [build, test, merge]

default:
  image: debian:12
  before_script:
    - apt-get update -qq
    - apt-get install -y -qq mesa-vulkan-drivers libvulkan1 vulkan-validationlayers >/dev/null

build:
  stage: build
  before_script:
    - apt-get update -qq
    - apt-get install -y -qq curl build-essential libvulkan-dev libshaderc-dev glslang-dev >/dev/null
    - curl -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal
  script:
    - . "$HOME/.cargo/env" && cargo build --release --locked
  artifacts:
    paths: [target/release/litmus]

conform:
  stage: test
  parallel: 4
  script:
    # Exit 1 on any unexpected result; the artifacts are kept either way for the merge.
    - target/release/litmus conform --shard auto --baseline conform/lavapipe-failures.csv
        --out "shards/conform-$CI_NODE_INDEX"
  artifacts:
    when: always
    paths: [shards/]
    reports:
      junit: shards/conform-*/junit.xml

dump:
  stage: test
  parallel: 3
  script:
    - target/release/litmus dump examples/default.toml --frames 120 --orbit 360 --shard auto
        --quiet --out "shards/frames-$CI_NODE_INDEX"
  artifacts:
    paths: [shards/]

merge:
  stage: merge
  when: always
  needs: [build, conform, dump]
  script:
    # Each merge finds its parts below shards/ (results.csv or frames.csv marks one).
    - target/release/litmus conform merge conform shards
    - target/release/litmus dump merge frames shards
    - cd frames && sha256sum -c --quiet SHA256SUMS
  artifacts:
    when: always
    paths: [conform/, frames/]
    expose_as: conformance report
    reports:
      junit: conform/junit.xml
