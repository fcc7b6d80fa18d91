# litmus's conformance run and a dump, sharded over a Kubernetes Indexed Job, then merged:
#
#   kubectl apply -f examples/ci/kubernetes-job.yaml
#   kubectl wait --for=condition=complete --timeout=30m job/litmus-shards
#   kubectl apply -f examples/ci/kubernetes-merge.yaml
#
# An Indexed Job gives each pod JOB_COMPLETION_INDEX (0-based) but not the pod count, so the
# count goes on the command line: `--shard auto/4` with completions: 4 (litmus refuses a plain
# `auto` there, and an index outside 0..4). The image is any with litmus and a Vulkan driver
# (lavapipe: mesa-vulkan-drivers); results go to a shared volume, one folder per pod.
apiVersion: batch/v1
kind: Job
metadata:
  name: litmus-shards
spec:
  completions: 4
  parallelism: 4
  completionMode: Indexed
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: litmus
          image: registry.example.com/litmus:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              litmus conform --shard auto/4 --baseline /litmus/conform/lavapipe-failures.csv
              --out /results/pods/$JOB_COMPLETION_INDEX/conform;
              s=$?;
              litmus dump /litmus/examples/default.toml --frames 120 --orbit 360
              --shard auto/4 --quiet --out /results/pods/$JOB_COMPLETION_INDEX/frames
              && exit $s
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim: { claimName: litmus-results }
