# A Monte Carlo batch as a Kubernetes Indexed Job: one shard per completion
# index, the same split as the Slurm array in scripts/slurm/. NOT TESTED in
# this project's CI (no cluster here); see README, "Monte Carlo on a cluster".
#
# Assumes an image with the `marcopolo` binary on PATH (build it from this
# repository: `cargo build --release`, copy target/release/marcopolo into any
# small base image), the scenario in a ConfigMap and a ReadWriteMany volume
# for the shards. Afterwards, from any pod that mounts the volume:
#   cat /out/runs-*.jsonl > /out/runs.jsonl && marcopolo report /out/runs.jsonl --png /out/capture.png
apiVersion: v1
kind: ConfigMap
metadata:
  name: marcopolo-scenario
data:
  # kubectl create configmap marcopolo-scenario --from-file=scenarios/figure2.toml
  # fills this from the repository's file; the key is the file name.
  figure2.toml: ""
---
apiVersion: batch/v1
kind: Job
metadata:
  name: marcopolo-batch
spec:
  completionMode: Indexed
  completions: 16          # shards: --shard I/16
  parallelism: 16
  backoffLimit: 32         # a retried index resumes its own file (--resume)
  template:
    spec:
      restartPolicy: OnFailure
      # batch stops new seeds on SIGTERM and exits once the runs in flight
      # are written; give it time to finish one run per core.
      terminationGracePeriodSeconds: 60
      containers:
        - name: batch
          image: marcopolo:latest            # your image with the binary
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec marcopolo batch /scenario/figure2.toml
              --seeds 0..16000
              --shard "${JOB_COMPLETION_INDEX}/16"
              --jobs 2 --resume
              --out "/out/runs-${JOB_COMPLETION_INDEX}.jsonl"
          resources:
            requests: { cpu: "2", memory: "1Gi" }
            limits: { cpu: "2", memory: "2Gi" }
          volumeMounts:
            - { name: scenario, mountPath: /scenario, readOnly: true }
            - { name: out, mountPath: /out }
      volumes:
        - name: scenario
          configMap: { name: marcopolo-scenario }
        - name: out
          persistentVolumeClaim: { claimName: marcopolo-runs }   # ReadWriteMany
