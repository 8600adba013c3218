# A Kubernetes indexed Job running one sweep in 8 shards (one pod a shard), writing to a
# shared volume. Build an image with the chimney binary and this checkout at /chimney.
#   kubectl apply -f deploy/k8s-sweep-job.yaml
# then merge from any pod or machine that mounts the volume:
#   chimney merge /results/alpha_mu --out /results/alpha_mu
apiVersion: batch/v1
kind: Job
metadata:
  name: chimney-sweep
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: chimney
          image: chimney:latest
          workingDir: /chimney
          # chimney reads JOB_COMPLETION_INDEX (set by Kubernetes) and CHIMNEY_SHARDS.
          env:
            - name: CHIMNEY_SHARDS
              value: "8"
          command: ["chimney", "batch", "worlds/sweeps/alpha_mu.toml", "--jobs", "2", "--out", "/results/alpha_mu"]
          resources:
            requests: { cpu: "2" }
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim: { claimName: chimney-results }
