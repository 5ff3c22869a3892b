# A sharded `cefm batch` run as a Kubernetes Indexed Job, plus the merge Job that joins the
# shard reports. The same shard contract as Slurm arrays: pod I of N segments the inputs at
# positions I, I+N, ... of the sorted manifest (cefm reads I from JOB_COMPLETION_INDEX and N
# from --shard-count), and outputs that exist are skipped, so a retried pod redoes only what
# is missing.
#
#   # a ReadWriteMany volume "cefm-data" holding /data/manifest.txt (paths under /data) and
#   # the meshes; an image with cefm on PATH (change `image:` below)
#   kubectl apply -f cefm-indexed-job.yaml -l cefm-step=shards
#   kubectl wait --for=condition=complete --timeout=24h job/cefm-batch
#   kubectl apply -f cefm-indexed-job.yaml -l cefm-step=merge
#   kubectl wait --for=condition=complete --timeout=1h job/cefm-merge
#   # results: /data/out/<stem>.seg, /data/out/report.ndjson
#
# To change the shard count, change `completions` and SHARDS together.
apiVersion: batch/v1
kind: Job
metadata:
  name: cefm-batch
  labels:
    app: cefm
    cefm-step: shards
spec:
  completionMode: Indexed
  completions: 4        # N shards (= SHARDS below)
  parallelism: 4        # pods at once
  backoffLimit: 8       # retries over all indexes (Kubernetes >= 1.29: backoffLimitPerIndex)
  template:
    metadata:
      labels:
        app: cefm
    spec:
      restartPolicy: Never
      containers:
        - name: cefm
          image: cefm:latest
          env:
            # Set by Kubernetes for Indexed Jobs; spelled out for clusters that only annotate.
            - name: JOB_COMPLETION_INDEX
              valueFrom:
                fieldRef:
                  fieldPath: metadata.annotations['batch.kubernetes.io/job-completion-index']
            - name: SHARDS
              value: "4"
            - name: THREADS
              value: "2"        # = the CPU request
            - name: FORMATS
              value: "seg"      # comma-separated: seg,ply,obj,glb,json
          command: ["/bin/sh", "-c"]
          args:
            - >-
              mkdir -p /data/out/reports &&
              exec cefm batch --manifest /data/manifest.txt --out-dir /data/out
              --format "$FORMATS" --shard-count "$SHARDS" --threads "$THREADS"
              --skip-existing --report "/data/out/reports/shard-$JOB_COMPLETION_INDEX.ndjson"
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
            limits:
              memory: 4Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: cefm-data
---
apiVersion: batch/v1
kind: Job
metadata:
  name: cefm-merge
  labels:
    app: cefm
    cefm-step: merge
spec:
  backoffLimit: 2
  template:
    metadata:
      labels:
        app: cefm
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: cefm:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec cefm report merge /data/out/reports/shard-*.ndjson
              -o /data/out/report.ndjson
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: cefm-data
