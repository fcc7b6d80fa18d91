# After examples/ci/kubernetes-job.yaml completes: merge the pods' results into one run's and
# the pods' frames into one dump (each merge finds its parts below /results/pods).
apiVersion: batch/v1
kind: Job
metadata:
  name: litmus-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: registry.example.com/litmus:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              litmus conform merge /results/merged/conform /results/pods;
              s=$?;
              litmus dump merge /results/merged/frames /results/pods && exit $s
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim: { claimName: litmus-results }
