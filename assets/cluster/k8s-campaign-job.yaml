# A glovetwin campaign as a Kubernetes Indexed Job: one pod per shard, the shard index from
# JOB_COMPLETION_INDEX (set by Kubernetes in Indexed mode); `--shards` must equal
# `completions`. The manifest and results live on a volume every pod mounts (a ReadWriteMany
# claim). A pod that fails is retried for its index (backoffLimitPerIndex) and skips the trials
# its shard already wrote.
#
#   glovetwin campaign plan spec.toml --out manifest.jsonl   # then copy it onto the volume
#   kubectl apply -f assets/cluster/k8s-campaign-job.yaml
#   glovetwin campaign report results                        # from the volume, when done
apiVersion: batch/v1
kind: Job
metadata:
  name: glovetwin-campaign
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          # An image with the glovetwin binary (cargo build --release) on its PATH.
          image: glovetwin:latest
          command:
            - glovetwin
            - campaign
            - run
            - /data/manifest.jsonl
            - --shards
            - "8"
            - --out
            - /data/results
            - --jobs
            - "2"
            - --quiet
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
            limits:
              cpu: "2"
              memory: 2Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: glovetwin-campaign
