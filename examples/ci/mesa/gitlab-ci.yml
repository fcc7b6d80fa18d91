# litmus in a Mesa-style CI job: deqp-runner runs the suite file beside this one (both drivers),
# as Mesa's .gitlab-ci/deqp-runner.sh runs deqp-vk. Copy to .gitlab-ci.yml, or into a pipeline
# that already has deqp-runner jobs: litmus is then one more [[deqp]] entry.
#
# DEQP_FRACTION runs every N-th case (deqp-runner's --fraction) for a quick pre-merge job; the
# nightly job runs them all. The artifacts are Mesa's: results/failures.csv (a failing job's
# unexpected results, ready to become the next baseline), each failing case's QPA log with its
# images, and JUnit for GitLab's test report.
stages: [build, test]

variables:
  DEQP_RUNNER_VERSION: "0.24.0"

build:
  stage: build
  image: debian:12
  script:
    - apt-get update -qq
    - apt-get install -y -qq curl build-essential libvulkan-dev libshaderc-dev glslang-dev >/dev/null
    - curl -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal
    - . "$HOME/.cargo/env"
    - cargo install --locked --path . --root install
    - cargo install --locked deqp-runner --version "$DEQP_RUNNER_VERSION" --root install
  artifacts:
    paths: [install/]

.litmus-deqp:
  stage: test
  image: debian:12
  before_script:
    - apt-get update -qq
    - apt-get install -y -qq mesa-vulkan-drivers libvulkan1 chromium >/dev/null
    - cp install/bin/litmus /usr/local/bin/litmus
  script:
    # Exit 1 on any unexpected result; the artifacts are kept either way.
    - install/bin/deqp-runner suite --suite examples/ci/mesa/litmus.toml --output results
        --jobs "${FDO_CI_CONCURRENT:-2}" --fraction "${DEQP_FRACTION:-1}"
  after_script:
    - install/bin/deqp-runner junit --testsuite litmus --results results/failures.csv
        --output results/junit.xml --limit 50 --template "See $CI_JOB_URL/artifacts/results/{{testcase}}.qpa"
  artifacts:
    when: always
    paths:
      - results/failures.csv
      - results/results.csv
      - results/*.qpa
      - results/junit.xml
    reports:
      junit: results/junit.xml

litmus-premerge:
  extends: .litmus-deqp
  variables:
    DEQP_FRACTION: "4"

litmus-nightly:
  extends: .litmus-deqp
  rules:
    - if: $CI_PIPELINE_SOURCE == "schedule"
